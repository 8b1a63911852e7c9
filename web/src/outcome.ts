// Sends a command and follows it to its end: a 202 is followed at `GET /requests/{id}`
// until the console says how it ended. What each answer means is `answer.ts`'s.

import { api, ApiError } from './api';
import { answerOfError, answerOfOutcome, type Answer } from './answer';

/** Shows a message in the page's toast (`Context['notify']`). */
export type Notify = (message: string, kind?: 'info' | 'error' | 'pending') => void;

/** `show` for [`command`] through the toast: a pending outcome stays up until its end
 * replaces it. */
export const toToast =
  (notify: Notify) =>
  (a: Answer): void =>
    notify(a.text, a.kind === 'done' ? 'info' : a.kind === 'pending' ? 'pending' : 'error');

/** How often a request answered 202 is looked up. */
const FOLLOW_MS = 500;

const sleep = (ms: number) => new Promise((r) => window.setTimeout(r, ms));

/** Sends a command and tells `show` each answer it gets: at once, and for a 202 again
 * when `GET /requests/{id}` says it is done. The value is the command's reply when it
 * succeeded at once (a late success has none: the console keeps only its status). */
export async function command<T>(
  what: string,
  send: () => Promise<T>,
  show: (a: Answer) => void,
  { estop = false }: { estop?: boolean } = {},
): Promise<{ answer: Answer; value?: T }> {
  let answer: Answer;
  try {
    const value = await send();
    answer = { kind: 'done', text: what, late: false };
    show(answer);
    return { answer, value };
  } catch (e) {
    if (!(e instanceof ApiError)) throw e;
    answer = answerOfError(what, e, estop);
  }
  show(answer);
  while (answer.kind === 'pending') {
    await sleep(FOLLOW_MS);
    try {
      const next = answerOfOutcome(what, await api.get('/requests/{id}', { path: { id: answer.requestId } }), estop);
      if (next.kind !== 'pending') show(next);
      answer = next;
    } catch (e) {
      // The console not answering for a moment does not end the wait; anything else
      // (the outcome forgotten, the session gone) leaves it unknown, and says so.
      if (!(e instanceof ApiError) || e.status !== 0) {
        answer = { kind: 'unknown', text: `${what}: outcome unknown (${(e as ApiError).reason ?? e})` };
        show(answer);
      }
    }
  }
  return { answer };
}
