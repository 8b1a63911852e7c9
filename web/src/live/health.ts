// The real-time loop's health: lateness quantiles, missed deadlines, telemetry drops.

import type { Status } from '../api';
import { fmt, h, setText } from '../dom';

/** The loop's budget (docs/PERFORMANCE.md): p99 lateness of the 1 kHz loop under 100 µs. */
const P99_BUDGET_US = 100;

export class Health {
  readonly el: HTMLElement;
  private readonly cells: Record<string, HTMLElement> = {};
  private readonly units: Record<string, HTMLElement> = {};

  constructor() {
    const row = (key: string, label: string, unit: string, title: string) => {
      const v = h('span', { class: 'num', 'data-health': key }, '—');
      const u = h('span', { class: 'unit' }, unit);
      this.cells[key] = v;
      this.units[key] = u;
      return h('div', { class: 'kv', title }, h('span', { class: 'k' }, label), v, u);
    };
    this.el = h(
      'div',
      { class: 'panel health', id: 'live-health' },
      h('h3', {}, 'Loop health'),
      h(
        'div',
        { class: 'kv-grid' },
        row('p50', 'late p50', 'µs', 'median lateness of a tick against its deadline'),
        row('p99', 'late p99', 'µs', `99th percentile of lateness; the budget is ${P99_BUDGET_US} µs`),
        row('max', 'late max', 'µs', 'largest lateness since the loop started'),
        row('missed', 'missed', '', 'ticks more than one period late'),
        row('dropped', 'dropped', '', 'telemetry samples the loop could not queue'),
        row('ticks', 'ticks', '', 'ticks done since the loop started'),
      ),
    );
  }

  update(s: Status): void {
    const l = s.loop_health;
    setText(this.cells.p50, fmt(l.late_p50_us, 1));
    setText(this.cells.p99, fmt(l.late_p99_us, 1));
    // A host-made spike of many milliseconds reads better in ms.
    const ms = l.late_max_us >= 10_000;
    setText(this.cells.max, ms ? fmt(l.late_max_us / 1000, 1) : fmt(l.late_max_us, 0));
    setText(this.units.max, ms ? 'ms' : 'µs');
    setText(this.cells.missed, String(l.missed_deadlines));
    setText(this.cells.dropped, String(l.telemetry_dropped));
    setText(this.cells.ticks, String(l.ticks));
    this.cells.p99.dataset.level = l.late_p99_us > P99_BUDGET_US ? 'warn' : 'ok';
    this.cells.missed.dataset.level = l.missed_deadlines > 0 ? 'warn' : 'ok';
    this.cells.dropped.dataset.level = l.telemetry_dropped > 0 ? 'warn' : 'ok';
  }
}
