// The tuning panel: the supervisor's settings as GET /gains returns them, applied with
// PUT /gains, the console's refusals shown beside them, and an undo stack of what was
// in force before each change. The adapted gains of the six legs are shown live from
// the telemetry.
//
// The form follows the document GET returns, key by key (jsonform.ts); what it must know
// of the API — which keys a PUT does not take back — comes from the OpenAPI snapshot's
// generated types at build time, so a renamed key fails the build instead of the panel.

import { api, ApiError, type Schemas, type Telemetry } from '../api';
import { telemetryNumber } from '../telemetry';
import { answerOfError, type Answer } from '../answer';
import { fmt, gate, h, setText } from '../dom';
import { command, type Notify } from '../outcome';
import { JsonForm, type Json } from './jsonform';

type Doc = { [key: string]: Json };
type GainsState = Schemas['GainsState'];
type GainsSettings = Schemas['GainsSettings'];

/** The keys GET /gains shows that PUT /gains does not take (the adapted gains): every key
 * of `GainsState` that `GainsSettings` lacks, no more and no fewer, or this does not
 * compile. A key the console sends beyond the snapshot's is edited and sent back. */
const READ_ONLY = { current: true } satisfies Record<Exclude<keyof GainsState, keyof GainsSettings>, true>;

export class Tuning {
  readonly el: HTMLElement;
  private readonly form: JsonForm;
  private readonly body = h('div', { class: 'tuning-body', id: 'gains-form' }, 'loading…');
  private readonly refusal = h('div', { class: 'refusal', id: 'gains-refusal', role: 'alert' });
  private readonly why = h('span', { class: 'why', id: 'gains-why' });
  private readonly apply = h('button', { type: 'button', class: 'primary', id: 'gains-apply' }, 'Apply');
  private readonly undo = h('button', { type: 'button', id: 'gains-undo' }, 'Undo');
  private readonly reload = h('button', { type: 'button', id: 'gains-reload', title: 'GET /gains again (discards edits)' }, 'Reload');
  private readonly save = h('button', { type: 'button', id: 'gains-save', title: 'POST /gains/save: keep these gains in the profile' }, 'Save to profile');
  private readonly current: HTMLElement[][] = [];
  private readonly readOnly = new Set(Object.keys(READ_ONLY));
  private inForce: Doc | null = null;
  private readonly history: Doc[] = [];
  private busy = false;
  private lastCurrentMs = 0;

  constructor(private readonly notify: Notify) {
    this.form = new JsonForm(this.readOnly);
    const table = h('table', { class: 'current-gains', id: 'current-gains' });
    table.append(h('thead', {}, h('tr', {}, h('th', {}, 'leg'), ...[1, 2, 3, 4, 5, 6].map((l) => h('th', { class: 'num' }, String(l))))));
    const tbody = h('tbody');
    for (const [g, unit] of [
      ['kp', ''],
      ['ki', '1/s'],
      ['kd', 's'],
    ]) {
      const cells = [1, 2, 3, 4, 5, 6].map((l) => h('td', { class: 'num', 'data-gain': `${g}${l}` }, '—'));
      this.current.push(cells);
      tbody.append(h('tr', {}, h('th', {}, g, unit ? h('span', { class: 'unit' }, ` ${unit}`) : ''), ...cells));
    }
    table.append(tbody);
    this.el = h(
      'div',
      { class: 'panel tuning', id: 'tuning' },
      h(
        'div',
        { class: 'panel-head' },
        h('h3', {}, 'Tuning · AIPID supervisor'),
        h('div', { class: 'buttons' }, this.apply, this.undo, this.reload, this.save),
      ),
      h(
        'div',
        { class: 'tuning-grid' },
        h('div', {}, this.body, h('div', { class: 'actions' }, this.why), this.refusal),
        h('div', { class: 'current' }, h('h4', {}, 'adapted gains now'), table),
      ),
    );
    this.body.addEventListener('input', () => this.check());
    this.body.addEventListener('change', () => this.check());
    this.apply.addEventListener('click', () => void this.put(null));
    this.undo.addEventListener('click', () => void this.put(this.history[this.history.length - 1] ?? null, true));
    this.reload.addEventListener('click', () => void this.load());
    this.save.addEventListener('click', () => void this.saveToProfile());
    void this.load();
  }

  /** The document as PUT takes it. */
  private sendable(doc: Doc): Doc {
    const out: Doc = {};
    for (const [k, v] of Object.entries(doc)) if (!this.readOnly.has(k)) out[k] = v;
    return out;
  }

  private render(state: GainsState): void {
    const doc: Doc = state;
    this.inForce = this.sendable(doc);
    this.body.replaceChildren(this.form.render(doc));
    this.check();
  }

  async load(): Promise<void> {
    try {
      this.render(await api.get('/gains'));
      setText(this.refusal, '');
    } catch (e) {
      this.showAnswer(answerOfError('gains', e as ApiError));
    }
  }

  private check(): Doc | null {
    const r = this.form.read();
    let why = '';
    if ('errors' in r) why = `fix first — ${r.errors.join('; ')}`;
    else if (!this.form.changed()) why = 'nothing changed';
    if (this.busy) why = 'applying…';
    gate(this.apply, why === '', why, 'PUT /gains: applied at the next tick of a running observation and kept for the next ones');
    setText(this.why, why === 'nothing changed' ? '' : why);
    const depth = this.history.length;
    this.undo.textContent = depth ? `Undo (${depth})` : 'Undo';
    gate(this.undo, depth > 0 && !this.busy, 'nothing applied from this page yet', 'puts back the values in force before the last change');
    return 'value' in r ? r.value : null;
  }

  /** A refusal word for word in the panel; anything but a success in the toast too. */
  private showAnswer(a: Answer): void {
    if (a.kind === 'refused') {
      this.refusal.replaceChildren(h('span', { class: 'status' }, `refused (${a.status})`), ' ', h('span', { class: 'reason' }, a.reason));
    } else {
      this.refusal.replaceChildren(...(a.kind === 'done' ? [] : [h('span', { class: 'outcome' }, a.text)]));
    }
    if (a.kind !== 'refused') this.notify(a.text, a.kind === 'done' ? 'info' : a.kind === 'pending' ? 'pending' : 'error');
  }

  /** PUTs the form (or, for undo, the previous values) and shows what the console now holds. */
  private async put(doc: Doc | null, isUndo = false): Promise<void> {
    const body = doc ?? this.check();
    if (!body || !this.inForce) return;
    const before = this.inForce;
    this.busy = true;
    this.check();
    try {
      // The form gives back the document GET returned, less the read-only keys, with its
      // types: a GainsSettings (plus any key the console has beyond the snapshot).
      const what = isUndo ? 'gains: previous values restored' : 'gains applied';
      const { answer, value } = await command(
        what,
        () => api.put('/gains', body as GainsSettings),
        (a) => this.showAnswer(a),
      );
      if (answer.kind === 'done') {
        if (isUndo) this.history.pop();
        else this.history.push(before);
        // A late success keeps only its status: what is in force is asked for.
        this.render(value ?? (await api.get('/gains')));
      }
    } catch (e) {
      this.showAnswer({ kind: 'unknown', text: `gains: ${(e as ApiError).reason ?? e}` });
    } finally {
      this.busy = false;
      this.check();
    }
  }

  private async saveToProfile(): Promise<void> {
    await command(
      'gains saved to the profile',
      () => api.post('/gains/save'),
      (a) => this.showAnswer(a),
    );
  }

  /** The adapted gains per leg, at most four times a second. */
  updateCurrent(t: Telemetry | null, nowMs: number): void {
    if (!t || nowMs - this.lastCurrentMs < 250) return;
    this.lastCurrentMs = nowMs;
    const digits = [3, 3, 4];
    ['kp', 'ki', 'kd'].forEach((g, r) => {
      for (let l = 0; l < 6; l++) setText(this.current[r][l], fmt(telemetryNumber(t, `${g}${l + 1}`), digits[r]));
    });
  }
}
