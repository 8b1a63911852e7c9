// The server's alarm list (GET /api/v1/alarms, and the whole list in every stream
// snapshot): severity, ISA-18.2 state, raised and cleared times, count, shelving. Ack,
// Shelve and Unshelve call the console; the list shown is always the server's, so every
// console sees the same acknowledgements.

import { api, ApiError, type AlarmView } from '../api';
import { gate, h, setText } from '../dom';
import { command, type Notify } from '../outcome';

const STATE_TEXT: Record<string, string> = {
  unack_active: 'active, unacknowledged',
  ack_active: 'active, acknowledged',
  unack_rtn: 'cleared, unacknowledged',
  shelved: 'shelved',
};

/** Shelving choices, s (the console allows up to 8 h). */
const SHELVE_S: [number, string][] = [
  [600, '10 min'],
  [3600, '1 h'],
  [8 * 3600, '8 h'],
];

function time(utc: string | undefined): string {
  return utc ? utc.slice(11, 19) : '—';
}

export class Alarms {
  readonly el: HTMLElement;
  private readonly list = h('ul', { class: 'alarm-list', id: 'alarm-list' });
  private readonly count = h('span', { class: 'alarm-count', id: 'alarm-count' }, '0');
  private readonly error = h('div', { class: 'form-error', id: 'alarm-error' });
  private alarms: AlarmView[] = [];
  private shown = '';

  constructor(private readonly notify: Notify = () => {}) {
    this.el = h('div', { class: 'panel alarms' }, h('div', { class: 'panel-head' }, h('h3', {}, 'Alarms ', this.count)), this.list, this.error);
    void api
      .get('/alarms')
      .then((b) => this.update(b.alarms))
      .catch(() => {});
  }

  /** The list as the server has it (a snapshot's `alarms`). */
  update(alarms: AlarmView[]): void {
    this.alarms = alarms;
  }

  private async act(send: () => Promise<unknown>): Promise<void> {
    const { answer } = await command('alarm', send, (a) => {
      setText(this.error, a.kind === 'done' ? '' : a.text);
      if (a.kind !== 'done') this.notify(a.text, a.kind === 'pending' ? 'pending' : 'error');
    });
    if (answer.kind !== 'done') return;
    try {
      const b = await api.get('/alarms');
      this.update(b.alarms);
      this.render();
    } catch (e) {
      const reason = e instanceof ApiError ? e.reason : String(e);
      setText(this.error, reason);
    }
  }

  /** Rebuilds the list if it changed (called once per frame at most). */
  render(): void {
    const key = JSON.stringify(this.alarms);
    if (key === this.shown) return;
    this.shown = key;
    const entries = this.alarms;
    const unacked = entries.filter((e) => e.state === 'unack_active' || e.state === 'unack_rtn');
    setText(this.count, String(entries.length));
    this.count.dataset.level = unacked.some((e) => e.severity === 'fault') ? 'fault' : unacked.length > 0 ? 'alarm' : '';
    const rows = entries.map((e) => {
      const path = { id: e.id };
      // Acknowledging and shelving are operator commands: gated by the role and the lease.
      const ack = h('button', { type: 'button', class: 'ack', 'data-needs': 'command' }, 'ack');
      gate(ack, e.state.startsWith('unack'), 'acknowledged already', 'Acknowledge on the console (every console sees it)');
      ack.addEventListener('click', () => void this.act(() => api.post('/alarms/{id}/ack', undefined, { path })));
      const controls: HTMLElement[] = [ack];
      if (e.state === 'shelved') {
        const un = h('button', { type: 'button', class: 'unshelve', 'data-needs': 'command' }, 'unshelve');
        gate(un, true, '', 'End the shelving now');
        un.addEventListener('click', () => void this.act(() => api.post('/alarms/{id}/unshelve', undefined, { path })));
        controls.push(un);
      } else if (e.severity !== 'fault') {
        const pick = h('select', { class: 'shelve-for', title: 'shelve for' }, ...SHELVE_S.map(([s, t]) => h('option', { value: String(s) }, t)));
        const sh = h('button', { type: 'button', class: 'shelve', 'data-needs': 'command' }, 'shelve');
        gate(sh, true, '', 'Hide it from the overall state for a while; it comes back by itself');
        sh.addEventListener('click', () => void this.act(() => api.post('/alarms/{id}/shelve', { duration_s: Number(pick.value) }, { path })));
        controls.push(pick, sh);
      }
      const when = e.cleared ? `${time(e.raised?.utc)}–${time(e.cleared.utc)}` : time(e.raised?.utc);
      const detail = [e.message, e.raised ? `raised at tick ${e.raised.tick}` : '', e.shelved_until ? `shelved until ${e.shelved_until}` : '']
        .filter(Boolean)
        .join(' · ');
      return h(
        'li',
        { 'data-id': e.id, 'data-severity': e.severity, 'data-state': e.state, 'data-active': String(e.active), title: detail },
        h('span', { class: 'sev' }, e.severity),
        h('span', { class: 'num time' }, when),
        h(
          'span',
          { class: 'text' },
          e.name,
          e.message ? h('span', { class: 'muted' }, `: ${e.message}`) : '',
          e.count > 1 ? h('span', { class: 'muted' }, ` ×${e.count}`) : '',
        ),
        h('span', { class: 'state' }, STATE_TEXT[e.state] ?? e.state),
        h('span', { class: 'alarm-actions' }, ...controls),
      );
    });
    if (rows.length === 0) rows.push(h('li', { class: 'empty' }, 'no alarms'));
    this.list.replaceChildren(...rows);
  }
}
