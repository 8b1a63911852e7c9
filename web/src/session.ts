// Who is signed in: the token (from the sign-in URL's fragment, then localStorage), the
// session the console reports for it, the command lease, and which controls that allows.
//
// The token never travels in a URL the browser keeps: it arrives in the fragment (which
// no server sees), is moved to localStorage and removed from the address bar at once.
// The first start's URL carries a one-time code instead (`#sign-in=…`, so that the
// console's log holds no token), which is traded for the admin token here.
// REST calls send it as `Authorization: Bearer`; the WebSocket, which cannot carry
// headers, sends it as `?access_token=` (the console takes that on the stream only and
// never logs URLs). Download links follow a one-use ticket instead (`main.ts`), since a
// link's URL stays in the history.

import type { Session } from './api';

const KEY = 'feedtrack.token';

/** Moves a `#token=…` fragment into storage, or trades a `#sign-in=…` code for the
 * admin token, and takes either out of the address bar; why a code was refused, or null. */
export async function takeSignInFromUrl(): Promise<string | null> {
  const m = location.hash.match(/^#(token|sign-in)=([A-Za-z0-9_]+)/);
  if (!m) return null;
  history.replaceState(null, '', `${location.pathname}${location.search}#/live`);
  if (m[1] === 'token') {
    localStorage.setItem(KEY, m[2]);
    return null;
  }
  // Plain fetch: `api.ts` signs its calls with the token this makes.
  try {
    const r = await fetch('/api/v1/session/first-admin', {
      method: 'POST',
      headers: { 'content-type': 'application/json' },
      body: JSON.stringify({ code: m[2] }),
    });
    const body = (await r.json().catch(() => ({}))) as { token?: string; error?: string };
    if (r.status === 201 && body.token) {
      localStorage.setItem(KEY, body.token);
      return null;
    }
    return `The sign-in link was refused: ${body.error ?? r.statusText}`;
  } catch (e) {
    return `The sign-in link could not be used: ${(e as Error).message}`;
  }
}

export function token(): string | null {
  return localStorage.getItem(KEY);
}

export function setToken(t: string | null): void {
  if (t) localStorage.setItem(KEY, t.trim());
  else localStorage.removeItem(KEY);
}

/** `url` with the token as `access_token`, for the stream, which cannot carry a header. */
export function withToken(url: string): string {
  const t = token();
  if (!t) return url;
  const u = new URL(url, location.href);
  u.searchParams.set('access_token', t);
  return u.toString();
}

/** What a control needs: the operator role with the lease, or the admin role. */
export type Needs = 'command' | 'admin';

// The controls the console's rules guard, by id; other panels may mark theirs with
// `data-needs="command"` or `data-needs="admin"`.
const NEEDS_BY_ID: Record<string, Needs> = {
  'start-submit': 'command',
  'schedule-submit': 'command',
  stop: 'command',
  'fault-reset': 'command',
  'gains-apply': 'command',
  'gains-undo': 'command',
  'gains-save': 'admin',
};

let current: Session | null = null;
const listeners: ((s: Session | null) => void)[] = [];

export function session(): Session | null {
  return current;
}

export function setSession(s: Session | null): void {
  current = s;
  for (const l of listeners) l(s);
}

export function onSession(l: (s: Session | null) => void): void {
  listeners.push(l);
  l(current);
}

/** Why the signed-in user may not use `b` now, or '' when they may. */
export function refusal(b: HTMLElement): string {
  const needs = (b.dataset.needs as Needs | undefined) ?? NEEDS_BY_ID[b.id];
  if (!needs || !current) return '';
  if (needs === 'admin') return current.may.administer ? '' : `needs the admin role; you are ${current.role}`;
  if (!current.may.command) return `needs the operator role; you are ${current.role}`;
  if (!current.holds_lease) {
    return current.lease.holder
      ? `${current.lease.holder} holds the command lease: ask for control`
      : 'take control first (no console holds the command lease)';
  }
  return '';
}

// Controls gated by the panels are gated again here when the session changes, with the
// panel's own last verdict.
const gated = new Map<HTMLButtonElement, [boolean, string, string]>();

/** Enables or disables a control with a reason: the panel's, then the session's. */
export function applyGate(b: HTMLButtonElement, enabled: boolean, why: string, whenEnabled: string): void {
  gated.set(b, [enabled, why, whenEnabled]);
  const denied = refusal(b);
  b.disabled = !enabled || denied !== '';
  b.title = denied || (enabled ? whenEnabled : why);
}

onSession(() => {
  for (const [b, [enabled, why, whenEnabled]] of gated) {
    if (!b.isConnected) {
      gated.delete(b);
      continue;
    }
    applyGate(b, enabled, why, whenEnabled);
  }
  // Controls no panel gates (shown or hidden by their panel) follow the session alone.
  for (const [id] of Object.entries(NEEDS_BY_ID)) {
    const b = document.getElementById(id) as HTMLButtonElement | null;
    if (b && !gated.has(b)) {
      const denied = refusal(b);
      b.disabled = denied !== '';
      if (denied) b.title = denied;
    }
  }
});
