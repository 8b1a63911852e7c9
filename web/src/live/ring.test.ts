import { describe, expect, test } from 'vitest';
import { Ring } from './ring';

/** The newest `capacity` values of `all`, oldest first: what a window must show. */
const tail = (all: number[], capacity: number) => all.slice(Math.max(0, all.length - capacity));

describe('Ring', () => {
  test('fills up to its capacity, oldest first', () => {
    const r = new Ring(4, 1);
    expect(r.length).toBe(0);
    expect([...r.view(0)]).toEqual([]);
    for (const v of [1, 2, 3]) r.push([v]);
    expect(r.length).toBe(3);
    expect([...r.view(0)]).toEqual([1, 2, 3]);
  });

  test('after any number of samples the window is the newest `capacity`, in order', () => {
    // Past the end of the doubled buffer several times, through every phase of it.
    const capacity = 3;
    const r = new Ring(capacity, 2);
    const pushed: number[] = [];
    for (let i = 1; i <= 5 * capacity + 2; i++) {
      r.push([i, -i]);
      pushed.push(i);
      expect([...r.view(0)], `after ${i}`).toEqual(tail(pushed, capacity));
      expect([...r.view(1)], `column 1 after ${i}`).toEqual(tail(pushed, capacity).map((v) => -v));
      expect(r.length).toBe(Math.min(i, capacity));
    }
  });

  test('the window is a view on the preallocated column, not a copy', () => {
    const r = new Ring(2, 1);
    const column = r.columns[0];
    for (let i = 0; i < 9; i++) r.push([i]);
    expect(r.columns[0]).toBe(column);
    expect(r.view(0).buffer).toBe(column.buffer);
  });

  test('NaN marks an unknown value and stays NaN', () => {
    const r = new Ring(2, 1);
    r.push([NaN]);
    r.push([1]);
    expect(Number.isNaN(r.view(0)[0])).toBe(true);
  });

  test('clear empties the window', () => {
    const r = new Ring(2, 1);
    for (let i = 0; i < 5; i++) r.push([i]);
    r.clear();
    expect(r.length).toBe(0);
    r.push([7]);
    expect([...r.view(0)]).toEqual([7]);
  });
});
