// What a command's answer means to the operator. Besides success and refusal the console
// has three answers that are neither, and the page must not show them as either: 202
// (the handler outlived the deadline and goes on; `GET /requests/{id}` tells how it
// ended), 429 (requests without a valid token are being refused; `Retry-After` says when
// to try again) and, for the E-stop only, 503 (the loop has not confirmed it within 2 s:
// it stays and acts on the loop's next tick, but nothing says it has acted yet).

import type { ApiError, Schemas } from './api';

export type RequestOutcome = Schemas['RequestOutcome'];

/** One command's answer as the operator is told it. */
export type Answer =
  | { kind: 'done'; text: string; /** Done after the console's deadline (a 202 followed). */ late: boolean }
  | { kind: 'pending'; text: string; requestId: number }
  | { kind: 'refused'; text: string; status: number; reason: string }
  | { kind: 'limited'; text: string; retryAfterS: number | null }
  | { kind: 'unconfirmed'; text: string }
  | { kind: 'unknown'; text: string };

/** The seconds a `Retry-After` header asks for (a number of seconds or an HTTP date,
 * RFC 9110 §10.2.3), `null` without a usable one. */
export function retryAfterS(header: string | null, nowMs: number): number | null {
  if (header === null) return null;
  const v = header.trim();
  if (/^\d+$/.test(v)) return Number(v);
  // An HTTP date names its day and month; `Date.parse` alone takes "-1" for a year.
  const at = /^[A-Za-z]{3}, /.test(v) ? Date.parse(v) : NaN;
  return Number.isNaN(at) ? null : Math.max(0, Math.ceil((at - nowMs) / 1000));
}

/** The answer of a request that did not succeed at once. `estop`: the E-stop, whose 503
 * is an unconfirmed stop, not a refusal. */
export function answerOfError(what: string, e: Pick<ApiError, 'status' | 'reason' | 'retryAfterS' | 'accepted'>, estop = false): Answer {
  if (e.status === 202 && e.accepted) {
    return { kind: 'pending', text: `${what}: accepted, outcome pending (request ${e.accepted.request_id})`, requestId: e.accepted.request_id };
  }
  if (e.status === 429) {
    const when = e.retryAfterS === null ? 'retry in a moment' : `retry in ${e.retryAfterS} s`;
    return {
      kind: 'limited',
      text: `${what} not sent: the console is refusing requests without a valid token (too many); sign in again or ${when}`,
      retryAfterS: e.retryAfterS,
    };
  }
  if (estop && e.status === 503) {
    return { kind: 'unconfirmed', text: `E-STOP NOT CONFIRMED: the loop has not confirmed it (${e.reason}); it is not known to have acted` };
  }
  if (e.status === 0) return { kind: 'unknown', text: `${what}: outcome unknown: ${e.reason}` };
  return { kind: 'refused', text: `${what} refused (${e.status}): ${e.reason}`, status: e.status, reason: e.reason };
}

/** The answer `GET /requests/{id}` gives of a request answered 202. */
export function answerOfOutcome(what: string, o: RequestOutcome, estop = false): Answer {
  if (o.state !== 'done') {
    return { kind: 'pending', text: `${what}: accepted, outcome pending (request ${o.request_id})`, requestId: o.request_id };
  }
  const status = o.status ?? 0;
  if (status >= 200 && status < 300) return { kind: 'done', text: `${what}: done (answered after the deadline)`, late: true };
  const reason = o.reason || `status ${status}`;
  if (estop && status === 503)
    return { kind: 'unconfirmed', text: `E-STOP NOT CONFIRMED: the loop has not confirmed it (${reason}); it is not known to have acted` };
  return { kind: 'refused', text: `${what} refused (${status}): ${reason}`, status, reason };
}
