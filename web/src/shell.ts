// The header every page shares: simulated-hardware banner, connection, mode, run, hour
// angle, and the E-stop that is always one click away.

import { api, ApiError } from './api';
import type { Context } from './context';

function el<T extends HTMLElement>(id: string): T {
  return document.getElementById(id) as T;
}

export function mountShell(ctx: Context): void {
  el('sim-banner').hidden = !ctx.health.simulated;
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
    run.textContent = s.run_id === null ? 'no run' : `run ${s.run_id}`;
    ha.textContent = s.hour_angle_deg === null ? 'H —' : `H ${s.hour_angle_deg.toFixed(3)}°`;
    // The overall alarm state, rolled up by the console from every unshelved alarm.
    const overall = (s as { alarm_state?: string }).alarm_state ?? '—';
    alarmState.textContent = overall;
    alarmState.dataset.state = overall;
  });
  el<HTMLButtonElement>('estop').addEventListener('click', async () => {
    try {
      await api.post('/estop');
      ctx.notify('E-stop: the machine is stopped', 'error');
    } catch (e) {
      ctx.notify(`E-stop refused: ${(e as ApiError).reason ?? e}`, 'error');
    }
  });
}
