// The observing schedule (GET /schedule): each entry's start, what it observes and how
// it went — queued, started (with its run and that run's outcome) or skipped (with the
// console's reason) — and whether the schedule runs or is paused, and why. Entries are
// added from the start form; a queued one can be removed, and the schedule paused and
// resumed. The list shown is always the console's, read again whenever the stream says
// the schedule changed.

import { api, ApiError, type Schemas, type StreamMessage } from '../api';
import { gate, h, setText } from '../dom';
import { command, type Notify } from '../outcome';

type Entry = Schemas['ScheduleEntry'];
type ScheduleBody = Schemas['ScheduleBody'];

/** How often the list is read without a word from the stream (a start's lead moves). */
const REFRESH_MS = 30_000;

/** What an entry observes, in a few words. */
function what(e: Entry): string {
  const o = e.observation;
  const deg = (v: number | null | undefined) => (typeof v === 'number' ? `${v.toFixed(3)}°` : '?');
  const source = o.source?.name ?? (o.source ? `RA ${deg(o.source.ra_deg)}, Dec ${deg(o.source.dec_deg)}` : `δ ${deg(o.declination_deg)}`);
  return `${e.mode} · ${source}${e.label ? ` · ${e.label}` : ''}`;
}

export class SchedulePanel {
  readonly el: HTMLElement;
  private readonly state = h('p', { class: 'note', id: 'schedule-state', 'aria-live': 'polite' });
  private readonly list = h('ul', { class: 'schedule-list', id: 'schedule-list' });
  private readonly error = h('div', { class: 'form-error', id: 'schedule-error', role: 'alert' });
  private readonly pause = h('button', { type: 'button', id: 'schedule-pause', class: 'cmd', 'data-needs': 'command' }, 'Pause');
  private readonly resume = h('button', { type: 'button', id: 'schedule-resume', class: 'cmd', 'data-needs': 'command' }, 'Resume');
  private shown = '';
  /** The queued entry whose start is being changed, and the text typed so far: kept
   * across re-renders (a refresh must not lose what is being typed). */
  private editing: { id: number; text: string } | null = null;
  private last: ScheduleBody | null = null;

  constructor(private readonly notify: Notify) {
    this.pause.addEventListener('click', () => void this.act('pause the schedule', () => api.post('/schedule/pause', {})));
    this.resume.addEventListener('click', () => void this.act('resume the schedule', () => api.post('/schedule/resume')));
    this.el = h(
      'div',
      { class: 'panel schedule', id: 'schedule' },
      h('div', { class: 'panel-head' }, h('h3', {}, 'Schedule'), h('span', { class: 'actions' }, this.pause, this.resume)),
      this.state,
      this.list,
      this.error,
    );
    void this.refresh();
    window.setInterval(() => void this.refresh(), REFRESH_MS);
  }

  /** Reads the list again when the stream says the schedule or a run changed. */
  onMessage(m: StreamMessage): void {
    if (m.type !== 'event') return;
    const kind = m.event.kind;
    if (kind.startsWith('schedule_') || kind === 'run_ended') void this.refresh();
  }

  async refresh(): Promise<void> {
    try {
      this.render(await api.get('/schedule'));
      setText(this.error, '');
    } catch (e) {
      setText(this.error, `the schedule could not be read: ${e instanceof ApiError ? e.reason : String(e)}`);
    }
  }

  private async act(what: string, send: () => Promise<unknown>): Promise<void> {
    const { answer } = await command(what, send, (a) => {
      setText(this.error, a.kind === 'done' ? '' : a.text);
      if (a.kind !== 'done') this.notify(a.text, a.kind === 'pending' ? 'pending' : 'error');
    });
    if (answer.kind === 'done') await this.refresh();
  }

  private render(s: ScheduleBody, force = false): void {
    const key = JSON.stringify(s);
    if (key === this.shown && !force) return;
    this.shown = key;
    this.last = s;
    if (this.editing && !s.entries.some((e) => e.id === this.editing?.id && e.state === 'queued')) this.editing = null;
    const queued = s.entries.filter((e) => e.state === 'queued').length;
    this.state.dataset.kind = s.paused ? 'paused' : 'running';
    setText(
      this.state,
      s.paused
        ? `paused: ${s.paused_reason ?? ''} — nothing begins until it is resumed; an entry whose time passes is skipped`
        : `running: ${queued} queued, each begun by the console at its time`,
    );
    gate(this.pause, !s.paused, 'paused already', 'Hold the schedule: no entry begins (POST /schedule/pause)');
    gate(this.resume, s.paused, 'the schedule runs', 'Let the schedule begin its entries again (POST /schedule/resume)');
    const rows = s.entries.map((e) => {
      const controls: HTMLElement[] = [];
      if (e.state === 'queued') {
        const remove = h('button', { type: 'button', class: 'remove', 'data-needs': 'command' }, 'remove');
        gate(remove, true, '', 'Take it out of the schedule (DELETE /schedule/{id})');
        remove.addEventListener('click', () => void this.act('remove the entry', () => api.del('/schedule/{id}', { path: { id: e.id } })));
        const move = h('button', { type: 'button', class: 'move', 'data-needs': 'command' }, 'move');
        gate(move, true, '', 'Give it another start (PUT /schedule/{id}), checked as a new entry is');
        move.addEventListener('click', () => {
          this.editing = this.editing?.id === e.id ? null : { id: e.id, text: e.start_utc };
          if (this.last) this.render(this.last, true);
        });
        controls.push(move, remove);
      }
      const edit = this.editing?.id === e.id ? this.moveForm(e) : '';
      const how =
        e.state === 'started' && e.run_id !== null
          ? h('a', { href: `#/runs/${e.run_id}`, class: 'run' }, `run ${e.run_id}${e.run_outcome ? `: ${e.run_outcome}` : ''}`)
          : e.state === 'skipped'
            ? h('span', { class: 'reason' }, e.reason ?? '')
            : '';
      return h(
        'li',
        { 'data-id': e.id, 'data-state': e.state, title: `ends by ${e.end_utc}${e.created_by ? `, queued by ${e.created_by}` : ''}` },
        h('span', { class: 'num time' }, e.start_utc.replace('T', ' ').replace(/(\.\d+)?Z$/, 'Z')),
        h('span', { class: 'text' }, what(e)),
        h('span', { class: 'state' }, e.state),
        h('span', { class: 'how' }, how),
        h('span', { class: 'schedule-actions' }, ...controls),
        edit,
      );
    });
    const focused = this.list.querySelector<HTMLInputElement>('.move-start') === document.activeElement;
    if (rows.length === 0) rows.push(h('li', { class: 'empty' }, 'nothing scheduled: add an observation from the form with a UTC start'));
    this.list.replaceChildren(...rows);
    if (focused) this.list.querySelector<HTMLInputElement>('.move-start')?.focus();
  }

  /** The form that gives queued entry `e` another start: its observation as it is. */
  private moveForm(e: Entry): HTMLElement {
    const input = h('input', { type: 'text', class: 'move-start', value: this.editing?.text ?? e.start_utc, 'aria-label': 'new start (UTC)', size: 22 });
    input.addEventListener('input', () => {
      if (this.editing) this.editing.text = input.value;
    });
    const save = h('button', { type: 'submit', class: 'move-save', 'data-needs': 'command' }, 'save');
    gate(save, true, '', 'Replace the entry with this start');
    const form = h('form', { class: 'move-form' }, input, save);
    form.addEventListener('submit', (ev) => {
      ev.preventDefault();
      const start = input.value.trim();
      void this.act('move the entry', async () => {
        const moved = await api.put('/schedule/{id}', { start_utc: start, observation: e.observation }, { path: { id: e.id } });
        this.editing = null;
        return moved;
      });
    });
    return form;
  }
}
