// The start-observation form: the mode (the paper's hour-angle track, or a source on
// the real clock tracked, drifted through, switched on and off, or mapped on the fly),
// and the fields of that mode only. Local checks only refuse what is not a number at
// all; every range (declination, hour angle, speed, a source's name, reachability) is
// the console's to judge, and its refusal is shown here word for word.

import { api, type Schemas, type Status } from '../api';
import { gate, h, setText } from '../dom';
import type { Answer } from '../answer';
import { command, type Notify } from '../outcome';
import { parseNumber } from './numbers';
import type { RunTrack } from './progress';

type StartObservation = Schemas['StartObservation'];
type ObservingMode = Schemas['ObservingMode'];
type OnOff = Schemas['OnOffObservation'];
type Otf = Schemas['OtfObservation'];

/** The numbers typed in by hand, each with the modes it belongs to. */
type NumberKey =
  | 'declination_deg'
  | 'hour_angle_start_deg'
  | 'hour_angle_end_deg'
  | 'feed_speed_mm_s'
  | 'ra_deg'
  | 'dec_deg'
  | 'duration_s'
  | 'offset_ra_arcmin'
  | 'offset_dec_arcmin'
  | 'on_s'
  | 'off_s'
  | 'slew_s'
  | 'cycles'
  | 'row_length_arcmin'
  | 'rows'
  | 'row_spacing_arcmin'
  | 'scan_speed_arcmin_s'
  | 'turnaround_s';

interface Field {
  key: NumberKey;
  label: string;
  unit: string;
  hint: string;
  value: string;
  modes: ObservingMode[];
  /** Blank leaves it to the console's default. */
  optional?: boolean;
  /** A count, not a measure. */
  whole?: boolean;
}

const SOURCE_MODES: ObservingMode[] = ['track', 'drift', 'on-off', 'otf'];
const MODES: { mode: ObservingMode; text: string; title: string }[] = [
  { mode: 'hour-angle', text: 'hour-angle', title: 'a declination over an hour-angle range (the paper’s experiment)' },
  { mode: 'track', text: 'track', title: 'follow a source from the start for the duration' },
  { mode: 'drift', text: 'drift', title: 'hold the feed where the source will be; the sky drifts through the beam' },
  { mode: 'on-off', text: 'on-off', title: 'the source and an offset position in turn' },
  { mode: 'otf', text: 'otf (map)', title: 'map about the source on the fly: rows scanned back and forth' },
];

/** The paper's track (σ = 30°, H from −8° to +8°) and sensible starts for the others. */
const FIELDS: Field[] = [
  { key: 'declination_deg', label: 'declination', unit: '°', hint: '−90…90', value: '30', modes: ['hour-angle'] },
  { key: 'hour_angle_start_deg', label: 'H start', unit: '°', hint: '−180…180', value: '-8', modes: ['hour-angle'] },
  { key: 'hour_angle_end_deg', label: 'H end', unit: '°', hint: '−180…180', value: '8', modes: ['hour-angle'] },
  { key: 'ra_deg', label: 'RA', unit: '°', hint: 'ICRS, 0…360', value: '', modes: SOURCE_MODES },
  { key: 'dec_deg', label: 'Dec', unit: '°', hint: 'ICRS, −90…90', value: '', modes: SOURCE_MODES },
  { key: 'duration_s', label: 'duration', unit: 's', hint: '> 0, at most 12 h', value: '600', modes: ['track', 'drift'] },
  { key: 'offset_ra_arcmin', label: 'off ΔRA', unit: '′', hint: 'Δα·cos δ, east +', value: '10', modes: ['on-off'], optional: true },
  { key: 'offset_dec_arcmin', label: 'off ΔDec', unit: '′', hint: 'north +', value: '', modes: ['on-off'], optional: true },
  { key: 'on_s', label: 'on', unit: 's', hint: 'per cycle', value: '60', modes: ['on-off'] },
  { key: 'off_s', label: 'off', unit: 's', hint: 'per cycle', value: '60', modes: ['on-off'] },
  { key: 'slew_s', label: 'move', unit: 's', hint: 'each way; blank: 10', value: '', modes: ['on-off'], optional: true },
  { key: 'cycles', label: 'cycles', unit: '', hint: '1…10000', value: '2', modes: ['on-off'], whole: true },
  { key: 'row_length_arcmin', label: 'row length', unit: '′', hint: 'on the sky', value: '20', modes: ['otf'] },
  { key: 'rows', label: 'rows', unit: '', hint: '1…1000', value: '5', modes: ['otf'], whole: true },
  { key: 'row_spacing_arcmin', label: 'spacing', unit: '′', hint: 'between rows', value: '3', modes: ['otf'], optional: true },
  { key: 'scan_speed_arcmin_s', label: 'scan speed', unit: '′/s', hint: 'on the sky', value: '1', modes: ['otf'] },
  { key: 'turnaround_s', label: 'turnaround', unit: 's', hint: 'blank: 10', value: '', modes: ['otf'], optional: true },
];

const PREDICTORS = ['kalman', 'paper', 'finite-difference', 'none'];

export class ObserveForm {
  readonly el: HTMLFormElement;
  private readonly fields = new Map<NumberKey, { field: Field; input: HTMLInputElement; msg: HTMLElement; row: HTMLElement }>();
  private readonly modeSelect: HTMLSelectElement;
  private readonly sourceName: HTMLInputElement;
  private readonly startUtc: HTMLInputElement;
  private readonly driftUtc: HTMLInputElement;
  private readonly scanAxis: HTMLSelectElement;
  /** Rows shown only in some modes (besides the number fields'). */
  private readonly modeRows: { row: HTMLElement; modes: ObservingMode[] }[] = [];
  private readonly sidereal: HTMLInputElement;
  private readonly predictor: HTMLSelectElement;
  private readonly supervisor: HTMLSelectElement;
  private readonly label: HTMLInputElement;
  private readonly submit = h('button', { type: 'submit', class: 'primary', id: 'start-submit' }, 'Start observation');
  private readonly scheduleSubmit = h('button', { type: 'button', class: 'cmd', id: 'schedule-submit' }, 'Add to schedule');
  private readonly why = h('span', { class: 'why', id: 'start-why' });
  private readonly refusal = h('div', { class: 'refusal', id: 'start-refusal', role: 'alert' });
  /** When the source is inside the workspace on the start's UTC day (`GET /visibility`). */
  private readonly visibility = h('p', { class: 'note', id: 'start-visibility', 'aria-live': 'polite' });
  private visibilityAsked = '';
  private visibilityTimer: ReturnType<typeof setTimeout> | undefined;
  private mode = '';
  private connected = false;
  private busy = false;

  constructor(
    private readonly onStarted: (runId: number, track: RunTrack | null) => void,
    private readonly onScheduled: () => void,
    private readonly notify: Notify,
    profilePredictor: string | undefined,
  ) {
    this.modeSelect = h('select', { name: 'mode', id: 'start-mode' }, ...MODES.map((m) => h('option', { value: m.mode, title: m.title }, m.text)));
    const rows: HTMLElement[] = [h('label', { class: 'field wide' }, h('span', { class: 'flabel' }, 'mode'), this.modeSelect)];
    this.sourceName = h('input', {
      type: 'text',
      name: 'source',
      id: 'start-source',
      placeholder: 'catalogue name, or RA and Dec',
      list: 'start-source-names',
      maxlength: 60,
    });
    this.startUtc = h('input', { type: 'text', name: 'start_utc', id: 'start-start_utc', value: 'now', placeholder: 'now or 2026-04-01T17:40:00Z' });
    this.driftUtc = h('input', { type: 'text', name: 'drift_utc', id: 'start-drift_utc', placeholder: 'blank: the middle of the hold' });
    this.scanAxis = h(
      'select',
      { name: 'scan_axis', id: 'start-scan_axis' },
      h('option', { value: 'ra' }, 'rows along RA'),
      h('option', { value: 'dec' }, 'rows along Dec'),
    );
    const textRow = (label: string, input: HTMLElement, modes: ObservingMode[]) => {
      const row = h('label', { class: 'field wide' }, h('span', { class: 'flabel' }, label), input);
      this.modeRows.push({ row, modes });
      return row;
    };
    rows.push(textRow('source', this.sourceName, SOURCE_MODES));
    // The hour-angle numbers and the source's coordinates come before the times, the
    // rest of each mode's numbers after them.
    const beforeTimes = (f: Field) => f.key === 'ra_deg' || f.key === 'dec_deg' || f.modes.includes('hour-angle');
    for (const f of FIELDS.filter(beforeTimes)) rows.push(this.numberRow(f));
    rows.push(
      textRow('start (UTC)', this.startUtc, SOURCE_MODES),
      textRow('drift at (UTC)', this.driftUtc, ['drift']),
      textRow('scan', this.scanAxis, ['otf']),
    );
    for (const f of FIELDS.filter((f) => !beforeTimes(f))) rows.push(this.numberRow(f));
    this.sidereal = h('input', { type: 'radio', name: 'rate', value: 'sidereal', id: 'rate-sidereal' });
    const feed = h('input', { type: 'radio', name: 'rate', value: 'feed', id: 'rate-feed', checked: true });
    const speedRow = this.numberRow({ key: 'feed_speed_mm_s', label: 'feed speed', unit: 'mm/s', hint: '> 0', value: '5', modes: ['hour-angle'] });
    const rateRow = h(
      'div',
      { class: 'field' },
      h('span', { class: 'flabel' }, 'rate'),
      h('span', { class: 'radios' }, h('label', {}, this.sidereal, ' sidereal'), h('label', {}, feed, ' speed')),
    );
    this.modeRows.push({ row: rateRow, modes: ['hour-angle'] });
    rows.push(rateRow, speedRow);
    this.predictor = h(
      'select',
      { name: 'predictor', id: 'start-predictor' },
      h('option', { value: '' }, profilePredictor ? `${profilePredictor} (profile)` : "profile's"),
      ...PREDICTORS.map((p) => h('option', { value: p }, p)),
    );
    this.supervisor = h(
      'select',
      { name: 'supervisor', id: 'start-supervisor', title: 'the AIPID supervisor; "as tuned" follows the gains panel' },
      h('option', { value: '' }, 'as tuned'),
      h('option', { value: 'on' }, 'on'),
      h('option', { value: 'off' }, 'off'),
    );
    this.label = h('input', { type: 'text', name: 'label', id: 'start-label', placeholder: 'for the run list', maxlength: 120 });
    rows.push(
      h('label', { class: 'field' }, h('span', { class: 'flabel' }, 'predictor'), this.predictor),
      h('label', { class: 'field' }, h('span', { class: 'flabel' }, 'supervisor'), this.supervisor),
      h('label', { class: 'field wide' }, h('span', { class: 'flabel' }, 'label'), this.label),
    );
    const names = h('datalist', { id: 'start-source-names' });
    this.el = h(
      'form',
      { class: 'panel observe', id: 'observe-form', novalidate: true },
      h('h3', {}, 'Start an observation'),
      h('div', { class: 'fields' }, ...rows),
      this.visibility,
      names,
      h('div', { class: 'actions' }, this.submit, this.scheduleSubmit, this.why),
      h('p', { class: 'note muted' }, 'Ranges, sources and reachability are checked by the console; its answer appears here.'),
      this.refusal,
    );
    for (const r of [this.sidereal, feed]) r.addEventListener('change', () => this.check());
    for (const s of [this.modeSelect, this.scanAxis]) s.addEventListener('change', () => this.check());
    this.el.addEventListener('input', () => {
      setText(this.refusal, '');
      this.check();
    });
    this.el.addEventListener('submit', (e) => {
      e.preventDefault();
      void this.start();
    });
    this.scheduleSubmit.addEventListener('click', () => void this.addToSchedule());
    // The catalogue's names for the source field's suggestions; without them it still
    // takes a name, which the console looks up.
    api
      .get('/sources')
      .then((sources) => names.replaceChildren(...sources.map((s) => h('option', { value: s.name }))))
      .catch(() => undefined);
    this.check();
  }

  private numberRow(f: Field): HTMLElement {
    const input = h('input', {
      type: 'text',
      inputmode: 'decimal',
      name: f.key,
      id: `start-${f.key}`,
      value: f.value,
      'aria-describedby': `msg-${f.key}`,
      size: 7,
    });
    const msg = h('span', { class: 'field-msg', id: `msg-${f.key}`, 'data-hint': f.hint }, f.hint);
    const row = h('label', { class: 'field' }, h('span', { class: 'flabel' }, f.label), input, h('span', { class: 'unit' }, f.unit), msg);
    this.fields.set(f.key, { field: f, input, msg, row });
    return row;
  }

  /** Shows the rows of the chosen mode, marks malformed fields and gates the submit
   * button; returns the request or null. */
  private check(): StartObservation | null {
    const mode = this.modeSelect.value as ObservingMode;
    for (const { row, modes } of this.modeRows) row.hidden = !modes.includes(mode);
    const byName = this.sourceName.value.trim() !== '';
    const useSpeed = !this.sidereal.checked;
    const numbers: Partial<Record<NumberKey, number>> = {};
    const problems: string[] = [];
    for (const [key, { field, input, msg, row }] of this.fields) {
      row.hidden = !field.modes.includes(mode);
      // Not asked for: hidden, a speed for the sidereal rate, coordinates beside a name.
      const unused = row.hidden || (key === 'feed_speed_mm_s' && !useSpeed) || ((key === 'ra_deg' || key === 'dec_deg') && byName);
      input.disabled = unused;
      if (unused || (field.optional && input.value.trim() === '')) {
        input.removeAttribute('aria-invalid');
        setText(msg, msg.dataset.hint ?? '');
        delete msg.dataset.error;
        continue;
      }
      const read = parseNumber(input.value);
      const r = 'value' in read && field.whole && !Number.isInteger(read.value) ? { error: 'not a whole number' } : read;
      if ('error' in r) {
        input.setAttribute('aria-invalid', 'true');
        setText(msg, r.error);
        msg.dataset.error = 'true';
        problems.push(`${field.label}: ${r.error}`);
      } else {
        input.removeAttribute('aria-invalid');
        setText(msg, msg.dataset.hint ?? '');
        delete msg.dataset.error;
        numbers[key] = r.value;
      }
    }
    if (SOURCE_MODES.includes(mode) && this.startUtc.value.trim() === '') problems.push('start: now or a UTC instant');
    let why = problems.length > 0 ? `fix first — ${problems.join('; ')}` : '';
    if (!why && !this.connected) why = 'the console does not answer';
    else if (!why && this.mode !== 'idle')
      why =
        this.mode === 'tracking' || this.mode === 'stopping'
          ? 'an observation is running: stop it first'
          : `the machine is ${this.mode || 'not ready'}: reset it first`;
    if (!why && this.busy) why = 'starting…';
    gate(this.submit, why === '', why, 'POST /observations');
    setText(this.why, why);
    // Scheduling needs no idle machine, only a start on the clock.
    const start = this.startUtc.value.trim();
    const whyNotSchedule =
      problems.length > 0
        ? `fix first — ${problems.join('; ')}`
        : !this.connected
          ? 'the console does not answer'
          : mode === 'hour-angle'
            ? 'the form schedules the source modes (an hour-angle entry: POST /schedule)'
            : start === 'now'
              ? 'a schedule entry starts at a UTC instant, not now'
              : this.busy
                ? 'sending…'
                : '';
    gate(this.scheduleSubmit, whyNotSchedule === '', whyNotSchedule, 'Queue it at its start (POST /schedule): the console begins it then');
    this.askVisibility(mode, numbers, byName);
    if (problems.length > 0) return null;
    const body = this.body(mode, numbers, byName);
    if (this.predictor.value) body.predictor = this.predictor.value;
    if (this.supervisor.value) body.supervisor = this.supervisor.value === 'on';
    if (this.label.value.trim()) body.label = this.label.value.trim();
    return body;
  }

  /** Asks, a moment after the source or the start last changed, when the source is
   * inside the workspace on the start's UTC day (today for `now`), and shows it. */
  private askVisibility(mode: ObservingMode, n: Partial<Record<NumberKey, number>>, byName: boolean): void {
    const start = this.startUtc.value.trim();
    const date = /^\d{4}-\d{2}-\d{2}/.test(start) ? start.slice(0, 10) : new Date().toISOString().slice(0, 10);
    const query = byName
      ? { name: this.sourceName.value.trim(), date }
      : n.ra_deg !== undefined && n.dec_deg !== undefined
        ? { ra_deg: n.ra_deg, dec_deg: n.dec_deg, date }
        : null;
    this.visibility.hidden = mode === 'hour-angle' || query === null;
    const key = this.visibility.hidden ? '' : JSON.stringify(query);
    if (key === this.visibilityAsked) return;
    this.visibilityAsked = key;
    clearTimeout(this.visibilityTimer);
    setText(this.visibility, '');
    if (!query) return;
    this.visibilityTimer = setTimeout(() => {
      api
        .get('/visibility', { query })
        .then((v) => {
          if (this.visibilityAsked !== key) return;
          const hhmm = (iso: string) => (iso.startsWith(v.day_end_utc.slice(0, 10)) ? '24:00' : iso.slice(11, 16));
          const spans = v.intervals.map((i) => `${hhmm(i.start_utc)}–${hhmm(i.end_utc)}`);
          this.visibility.dataset.kind = spans.length ? 'inside' : 'outside';
          setText(this.visibility, spans.length ? `in the workspace on ${v.date} (UTC): ${spans.join(', ')}` : `not in the workspace on ${v.date} (UTC)`);
        })
        .catch((e: unknown) => {
          if (this.visibilityAsked !== key) return;
          this.visibility.dataset.kind = 'unknown';
          setText(this.visibility, e instanceof Error ? e.message : String(e));
        });
    }, 300);
  }

  /** The request of `mode` from fields that all read (the optional ones may be absent). */
  private body(mode: ObservingMode, n: Partial<Record<NumberKey, number>>, byName: boolean): StartObservation {
    if (mode === 'hour-angle') {
      const body: StartObservation = {
        mode,
        declination_deg: n.declination_deg,
        hour_angle_start_deg: n.hour_angle_start_deg,
        hour_angle_end_deg: n.hour_angle_end_deg,
      };
      if (n.feed_speed_mm_s !== undefined) body.feed_speed_mm_s = n.feed_speed_mm_s;
      return body;
    }
    const body: StartObservation = {
      mode,
      source: byName ? { name: this.sourceName.value.trim() } : { ra_deg: n.ra_deg, dec_deg: n.dec_deg },
      start_utc: this.startUtc.value.trim(),
    };
    if (mode === 'track' || mode === 'drift') body.duration_s = n.duration_s;
    if (mode === 'drift' && this.driftUtc.value.trim()) body.drift_utc = this.driftUtc.value.trim();
    if (mode === 'on-off') {
      const onOff: OnOff = { on_s: n.on_s!, off_s: n.off_s!, cycles: n.cycles! };
      if (n.offset_ra_arcmin !== undefined) onOff.offset_ra_arcmin = n.offset_ra_arcmin;
      if (n.offset_dec_arcmin !== undefined) onOff.offset_dec_arcmin = n.offset_dec_arcmin;
      if (n.slew_s !== undefined) onOff.slew_s = n.slew_s;
      body.on_off = onOff;
    }
    if (mode === 'otf') {
      const otf: Otf = {
        scan_axis: this.scanAxis.value === 'dec' ? 'dec' : 'ra',
        row_length_arcmin: n.row_length_arcmin!,
        rows: n.rows!,
        scan_speed_arcmin_s: n.scan_speed_arcmin_s!,
      };
      if (n.row_spacing_arcmin !== undefined) otf.row_spacing_arcmin = n.row_spacing_arcmin;
      if (n.turnaround_s !== undefined) otf.turnaround_s = n.turnaround_s;
      body.otf = otf;
    }
    return body;
  }

  update(s: Status | null, connected: boolean): void {
    const mode = s?.mode ?? '';
    if (mode === this.mode && connected === this.connected) return;
    this.mode = mode;
    this.connected = connected;
    this.check();
  }

  /** The refusal box shows answer `a` of a start or an entry until the next. */
  private showAnswer(a: Answer, what: string): void {
    this.refusal.dataset.kind = a.kind;
    if (a.kind === 'refused') {
      this.refusal.replaceChildren(h('span', { class: 'status' }, `refused (${a.status})`), ' ', h('span', { class: 'reason' }, a.reason));
    } else if (a.kind === 'done') {
      this.refusal.replaceChildren(...(a.late ? [h('span', { class: 'outcome' }, `${what}: the console answered after its deadline`)] : []));
    } else {
      this.refusal.replaceChildren(h('span', { class: 'outcome' }, a.text));
    }
    if (a.kind !== 'done' && a.kind !== 'refused') this.notify(a.text, a.kind === 'pending' ? 'pending' : 'error');
    else if (a.kind === 'done' && a.late) this.notify(`observation ${what} (answered after the deadline)`);
  }

  private async addToSchedule(): Promise<void> {
    const body = this.check();
    if (!body || this.scheduleSubmit.disabled) return;
    const { start_utc: start, ...observation } = body;
    if (!start) return;
    this.busy = true;
    this.check();
    setText(this.refusal, '');
    try {
      const { value } = await command(
        'add to the schedule',
        () => api.post('/schedule', { start_utc: start, observation }),
        (a) => this.showAnswer(a, 'queued'),
      );
      if (value) {
        this.notify(`queued as schedule entry ${value.id} at ${value.start_utc}`);
        this.onScheduled();
      }
    } finally {
      this.busy = false;
      this.check();
    }
  }

  private async start(): Promise<void> {
    const body = this.check();
    if (!body || this.submit.disabled) return;
    this.busy = true;
    this.check();
    setText(this.refusal, '');
    try {
      // Every answer shows here until the next: a start answered 202 says so, and then
      // how it ended; the run itself appears on the stream once it has started.
      const { value } = await command(
        'start',
        () => api.post('/observations', body),
        (a) => this.showAnswer(a, 'started'),
      );
      if (value) {
        // A source's hour angles are the console's to compute: the run's record has them.
        const ha = body.mode === 'hour-angle' ? [body.hour_angle_start_deg, body.hour_angle_end_deg] : [];
        this.onStarted(
          value.run_id,
          typeof ha[0] === 'number' && typeof ha[1] === 'number' ? { label: body.label ?? '', hourAngleStartDeg: ha[0], hourAngleEndDeg: ha[1] } : null,
        );
        this.notify(`run ${value.run_id} started`);
      }
    } finally {
      this.busy = false;
      this.check();
    }
  }
}
