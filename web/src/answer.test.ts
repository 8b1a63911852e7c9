import { describe, expect, test } from 'vitest';
import { answerOfError, answerOfOutcome, retryAfterS } from './answer';

const error = (
  status: number,
  reason: string,
  extra: { retryAfterS?: number | null; accepted?: { request_id: number; outcome: string; message: string } } = {},
) => ({
  status,
  reason,
  retryAfterS: extra.retryAfterS ?? null,
  accepted: extra.accepted ?? null,
});

describe('retryAfterS', () => {
  test('seconds, an HTTP date, and nothing usable', () => {
    expect(retryAfterS('1', 0)).toBe(1);
    expect(retryAfterS(' 30 ', 0)).toBe(30);
    const now = Date.parse('Fri, 18 Dec 2026 16:00:00 GMT');
    expect(retryAfterS('Fri, 18 Dec 2026 16:00:05 GMT', now)).toBe(5);
    expect(retryAfterS('Fri, 18 Dec 2026 15:59:00 GMT', now)).toBe(0);
    expect(retryAfterS(null, 0)).toBeNull();
    expect(retryAfterS('soon', 0)).toBeNull();
    expect(retryAfterS('-1', 0)).toBeNull();
  });
});

describe('answerOfError', () => {
  test('a 202 is pending with its request id, never done or refused', () => {
    const a = answerOfError('start', error(202, 'accepted…', { accepted: { request_id: 7, outcome: 'pending', message: 'accepted…' } }));
    expect(a).toEqual({ kind: 'pending', requestId: 7, text: 'start: accepted, outcome pending (request 7)' });
  });

  test('a 429 says unauthenticated requests are refused and when to retry', () => {
    const a = answerOfError('fault reset', error(429, 'too many', { retryAfterS: 1 }));
    expect(a.kind).toBe('limited');
    expect(a.text).toMatch(/refusing requests without a valid token/);
    expect(a.text).toMatch(/retry in 1 s/);
    expect(answerOfError('x', error(429, 'too many')).text).toMatch(/retry in a moment/);
  });

  test("the E-stop's 503 is unconfirmed, not refused; another command's 503 is a refusal", () => {
    const a = answerOfError('E-stop', error(503, 'not confirmed within 2 s'), true);
    expect(a.kind).toBe('unconfirmed');
    expect(a.text).toMatch(/NOT CONFIRMED/);
    expect(a.text).not.toMatch(/stopped|refused/);
    expect(answerOfError('start', error(503, 'busy')).kind).toBe('refused');
  });

  test('a refusal keeps its status and reason word for word; no answer is unknown', () => {
    expect(answerOfError('start', error(409, 'the machine is not idle'))).toEqual({
      kind: 'refused',
      status: 409,
      reason: 'the machine is not idle',
      text: 'start refused (409): the machine is not idle',
    });
    expect(answerOfError('start', error(0, 'the console does not answer')).kind).toBe('unknown');
  });
});

describe('answerOfOutcome', () => {
  const outcome = (state: string, status: number | null, reason: string | null) => ({
    request_id: 3,
    request: 'POST /api/v1/observations',
    state,
    status,
    reason,
  });

  test('pending until done, then the handler’s real status', () => {
    expect(answerOfOutcome('start', outcome('pending', null, null)).kind).toBe('pending');
    expect(answerOfOutcome('start', outcome('done', 201, ''))).toEqual({ kind: 'done', late: true, text: 'start: done (answered after the deadline)' });
    expect(answerOfOutcome('start', outcome('done', 409, 'a run is in progress'))).toEqual({
      kind: 'refused',
      status: 409,
      reason: 'a run is in progress',
      text: 'start refused (409): a run is in progress',
    });
  });

  test('a late E-stop that ended unconfirmed stays unconfirmed', () => {
    expect(answerOfOutcome('E-stop', outcome('done', 503, 'not confirmed'), true).kind).toBe('unconfirmed');
    expect(answerOfOutcome('E-stop', outcome('done', 200, ''), true).kind).toBe('done');
  });
});
