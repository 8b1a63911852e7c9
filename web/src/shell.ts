// The header every page shares: simulated-hardware banner, who is signed in and the
// command lease, connection, mode, run, hour angle, and the E-stop that is always one
// click away. Also the sign-in box for a console without a valid token.

import { api, ApiError } from './api';
import type { Context } from './context';
import type { Answer } from './answer';
import { h } from './dom';
import { command, toToast } from './outcome';
import { onSession, session, setSession, setToken } from './session';

function el<T extends HTMLElement>(id: string): T {
  return document.getElementById(id) as T;
}

/** How often the session (and so the lease, which others may change) is read again; the
 * holder's reads also keep its lease from lapsing. */
const SESSION_POLL_MS = 5000;

/** The sign-in box: paste a token; it is checked against `GET /session` before the page
 * starts with it. */
export function showSignIn(reason: string): void {
  if (document.getElementById('signin')) return;
  const box = h('form', { id: 'signin', class: 'signin' });
  const input = h('input', { id: 'signin-token', type: 'password', autocomplete: 'off', placeholder: 'ft_…', size: '40', 'aria-label': 'token' });
  const why = h('p', { class: 'signin-why', id: 'signin-why' }, reason);
  box.append(
    h('h2', {}, 'Sign in to feedtrack'),
    h('p', { class: 'muted' }, 'Paste a token: the sign-in URL printed at the first start carries one, and `feedtrack token add` makes more.'),
    input,
    h('button', { type: 'submit', class: 'primary' }, 'Sign in'),
    why,
  );
  const signIn = async () => {
    setToken(input.value);
    try {
      await api.get('/session');
      location.reload();
    } catch (err) {
      setToken(null);
      why.textContent = `refused: ${(err as ApiError).reason ?? err}`;
    }
  };
  box.addEventListener('submit', (e) => {
    e.preventDefault();
    void signIn();
  });
  document.body.append(box);
  input.focus();
}

export function mountShell(ctx: Context): void {
  el('sim-banner').hidden = !ctx.health.simulated;
  const pills = document.querySelector('header .pills')!;
  const authOff = h(
    'span',
    { id: 'auth-off', class: 'pill auth-off', title: 'started with --auth off: anyone on this computer may command the machine' },
    'AUTH OFF',
  );
  const who = h('span', { id: 'who', class: 'pill', title: 'signed in as' });
  const lease = h('span', { id: 'lease', class: 'pill', title: 'who holds command authority' });
  const take = h('button', { type: 'button', id: 'take-control', class: 'lease-btn' }, 'Take control');
  const release = h('button', { type: 'button', id: 'release-control', class: 'lease-btn', title: 'DELETE /lease: give up command authority' }, 'Release');
  const grant = h('button', { type: 'button', id: 'grant-control', class: 'lease-btn' }, 'Hand over');
  pills.prepend(authOff, who, lease, take, release, grant);

  const refresh = async () => {
    try {
      setSession(await api.get('/session'));
    } catch (e) {
      if ((e as ApiError).status === 401) showSignIn(`signed out: ${(e as ApiError).reason}`);
    }
  };
  const leaseCall = async (send: () => Promise<unknown>, what: string) => {
    await command(what, send, toToast(ctx.notify));
    await refresh();
  };
  take.addEventListener('click', () => {
    const s = session();
    const force = !!s && s.role === 'admin' && !!s.lease.holder && !s.holds_lease;
    void leaseCall(() => api.post('/lease', { force }), force ? 'control taken over' : 'control taken');
  });
  release.addEventListener('click', () => void leaseCall(() => api.del('/lease'), 'control released'));
  grant.addEventListener('click', () => void leaseCall(() => api.post('/lease/grant'), 'control handed over'));

  onSession((s) => {
    if (!s) return;
    authOff.hidden = s.auth;
    who.textContent = s.auth ? `${s.name} · ${s.role}` : `${s.name} · ${s.role} (no sign-in)`;
    who.dataset.role = s.role;
    const l = s.lease;
    lease.textContent = !s.auth ? 'control: anyone' : l.holder ? `control: ${l.holder}${s.holds_lease ? ' (you)' : ''}` : 'control: free';
    lease.dataset.held = s.holds_lease ? 'self' : l.holder ? 'other' : 'free';
    lease.title = l.requested_by ? `${l.requested_by} asks for control` : 'who holds command authority (the command lease)';
    take.hidden = !s.auth || s.holds_lease;
    const forceable = s.role === 'admin' && !!l.holder;
    take.textContent = forceable ? 'Take over' : l.holder ? 'Ask for control' : 'Take control';
    take.disabled = !s.may.command;
    take.title = !s.may.command
      ? `needs the operator role; you are ${s.role}`
      : forceable
        ? `POST /lease with force: take command authority from ${l.holder}`
        : l.holder
          ? `POST /lease: asks ${l.holder} to hand over`
          : 'POST /lease: take command authority';
    release.hidden = !s.auth || !s.holds_lease;
    grant.hidden = !s.auth || !s.holds_lease || !l.requested_by;
    grant.textContent = l.requested_by ? `Hand over to ${l.requested_by}` : 'Hand over';
    grant.title = 'POST /lease/grant';
  });
  window.setInterval(() => void refresh(), SESSION_POLL_MS);
  window.addEventListener('feedtrack:unauthorized', (e) => showSignIn(`signed out: ${(e as CustomEvent).detail}`));

  const conn = el('conn');
  ctx.stream.onState((c, detail) => {
    conn.textContent = c === 'open' ? 'live' : c === 'connecting' ? 'connecting…' : `offline · ${detail}`;
    conn.dataset.state = c;
  });
  const mode = el('mode');
  const run = el('run');
  const ha = el('ha');
  const alarmState = el('alarm-state');
  ctx.stream.onMessage((m) => {
    if (m.type !== 'status') return;
    const s = m.status;
    mode.textContent = s.mode;
    mode.dataset.mode = s.mode;
    mode.title = s.fault ?? '';
    run.textContent = s.run_id === null || s.run_id === undefined ? 'no run' : `run ${s.run_id}`;
    ha.textContent = s.hour_angle_deg === null || s.hour_angle_deg === undefined ? 'H —' : `H ${s.hour_angle_deg.toFixed(3)}°`;
    // The overall alarm state, rolled up by the console from every unshelved alarm.
    const overall = s.alarm_state;
    alarmState.textContent = overall;
    alarmState.dataset.state = overall;
  });
}

/** The E-stop in the header, live from the page's first moment: it is in the static page,
 * and a press while the dashboard still loads must stop the machine, not be lost. */
export function armEstop(notify: Context['notify']): void {
  const button = el<HTMLButtonElement>('estop');
  // Loud and in the way until a press is confirmed: an E-stop the loop has not confirmed
  // (503) or whose answer came after the deadline (202) is not known to have acted.
  const text = h('span', { class: 'estop-unconfirmed-text' });
  const again = h('button', { type: 'button', id: 'estop-again', class: 'estop', title: 'POST /estop again' }, 'SEND E-STOP AGAIN');
  const banner = h('div', { id: 'estop-unconfirmed', class: 'estop-unconfirmed', role: 'alert', hidden: true }, text, again);
  button.closest('header')?.after(banner);
  const show = (a: Answer) => {
    // Only a confirmed E-stop takes the banner down: a refused or rate-limited one did
    // nothing, and must be as much in the way as an unconfirmed one.
    banner.hidden = a.kind === 'done';
    banner.dataset.kind = a.kind;
    const prefix = {
      done: '',
      unconfirmed: '',
      pending: 'E-STOP NOT YET CONFIRMED: ',
      unknown: 'E-STOP NOT CONFIRMED: ',
      refused: 'E-STOP DID NOT ACT: ',
      limited: 'E-STOP DID NOT ACT: ',
    };
    text.textContent = prefix[a.kind] + a.text;
    notify(a.kind === 'done' ? 'E-stop: the machine is stopped' : a.text, a.kind === 'pending' ? 'pending' : 'error');
  };
  const estop = () => void command('E-stop', () => api.post('/estop'), show, { estop: true });
  button.addEventListener('click', estop);
  again.addEventListener('click', estop);
}
