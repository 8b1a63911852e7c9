// #/runs/ID: one stored run — its parameters, metrics, events, CSV and Parquet downloads, and its
// stored telemetry plotted from the decimated series (never from the CSV).

import { api, ApiError, type GainsSettings, type Metrics, type RunDetail, type RunParameters, type SeriesBody } from '../api';
import type { Context, Page } from '../context';
import { h } from '../dom';
import { duration, fixed, initialGainsText, SPEC, startTime, stat, trackText } from './format';
import { outcomePill } from './outcome';
import { fetchSeries, plot, RUN_COLOURS, type Trace } from './plots';

const LEG_COLOURS = ['#58a6ff', '#f0883e', '#3fb950', '#d2a8ff', '#ff7b72', '#e3b341'];
const LEGS = [1, 2, 3, 4, 5, 6];
export const ERROR_COLUMNS = ['feed_meas_pos_err_mm', 'cabin_meas_pos_err_mm', 'feed_meas_point_err_deg', 'cabin_meas_point_err_deg'];
const LEG_COLUMNS = LEGS.flatMap((i) => [`leg${i}_cmd_m`, `leg${i}_act_m`]);

/** Rows of the metrics table: the summary's name, what it is, its unit, digits. */
export const METRIC_ROWS: { key: keyof Metrics; what: string; unit: string; digits: number; spec?: number }[] = [
  { key: 'feed_true_pos_err_mm', what: 'feed position error (true)', unit: 'mm', digits: 4, spec: SPEC.position_mm },
  { key: 'feed_meas_pos_err_mm', what: 'feed position error (as measured)', unit: 'mm', digits: 4, spec: SPEC.position_mm },
  { key: 'feed_true_point_err_deg', what: 'feed pointing error (true)', unit: '°', digits: 5, spec: SPEC.pointing_deg },
  { key: 'feed_meas_point_err_deg', what: 'feed pointing error (as measured)', unit: '°', digits: 5, spec: SPEC.pointing_deg },
  { key: 'cabin_true_pos_err_mm', what: 'cabin position error (true)', unit: 'mm', digits: 2 },
  { key: 'cabin_true_point_err_deg', what: 'cabin pointing error (true)', unit: '°', digits: 4 },
  { key: 'prediction_pos_err_mm', what: 'cabin prediction error, position', unit: 'mm', digits: 4 },
  { key: 'prediction_angle_err_deg', what: 'cabin prediction error, angle', unit: '°', digits: 5 },
];

function specCell(v: number | null | undefined, spec: number | undefined): 'ok' | 'over' | undefined {
  if (spec === undefined || v === null || v === undefined) return undefined;
  return v < spec ? 'ok' : 'over';
}

function metricsTable(run: RunDetail): HTMLElement {
  if (!run.metrics || Object.keys(run.metrics).length === 0)
    return h('p', { class: 'muted' }, run.outcome === 'running' ? 'Metrics come when the run ends.' : 'No metrics stored.');
  return h(
    'table',
    { class: 'metrics' },
    h('thead', {}, h('tr', {}, h('th'), h('th', { class: 'num' }, 'RMS'), h('th', { class: 'num' }, 'max'), h('th', { class: 'num' }, 'spec'))),
    h(
      'tbody',
      {},
      ...METRIC_ROWS.map((m) => {
        const s = stat(run.metrics, m.key);
        return h(
          'tr',
          { 'data-metric': m.key },
          h('td', {}, `${m.what} [${m.unit}]`),
          h('td', { class: 'num', 'data-spec': specCell(s?.rms, m.spec) }, fixed(s?.rms, m.digits)),
          h('td', { class: 'num' }, fixed(s?.max, m.digits)),
          h('td', { class: 'num muted' }, m.spec === undefined ? '' : `RMS < ${m.spec}`),
        );
      }),
    ),
  );
}

function parametersTable(run: RunDetail, ctx: Context): HTMLElement {
  // A run recorded by an older console may lack a field.
  const p: Partial<RunParameters> = run.parameters;
  const g: Partial<GainsSettings> = run.gains;
  const rows: [string, string][] = [
    ['track', trackText(run)],
    ['predictor', String(p.predictor ?? '—')],
    ['supervisor', p.supervisor === undefined ? '—' : p.supervisor ? 'on (AIPID)' : 'off (plan fed forward)'],
    ['AIPID γ, initial gains', Array.isArray(g.initial) ? `γ ${fixed(g.gamma_per_s, 3)} /s · ${initialGainsText(g.initial)}` : '—'],
    ['profile', run.profile],
    ['started', startTime(run.started_at_ms)],
    ['ended', run.ended_at_ms === null ? '—' : startTime(run.ended_at_ms)],
    [
      'recorded',
      `${duration(run, ctx.profile)} · ${run.ticks.toLocaleString('en')} ticks · ${run.ticks ? (run.telemetry_bytes / run.ticks).toFixed(0) : '—'} B/tick`,
    ],
  ];
  return h('table', { class: 'params' }, h('tbody', {}, ...rows.map(([k, v]) => h('tr', {}, h('th', {}, k), h('td', {}, v)))));
}

function eventsTable(run: RunDetail): HTMLElement {
  if (run.events.length === 0) return h('p', { class: 'muted' }, 'No events.');
  const head = ['time', 't [s]', 'kind', 'severity', 'message'].map((c) => h('th', { class: c === 't [s]' ? 'num' : undefined }, c));
  return h(
    'table',
    { class: 'events' },
    h('thead', {}, h('tr', {}, ...head)),
    h(
      'tbody',
      {},
      ...run.events.map((e) =>
        h(
          'tr',
          { 'data-severity': e.severity },
          h('td', { class: 'mono' }, startTime(e.at_ms)),
          h('td', { class: 'num' }, fixed(e.t_s, 3)),
          h('td', {}, e.kind),
          h('td', {}, h('span', { class: 'severity', 'data-severity': e.severity }, e.severity)),
          h('td', {}, e.message),
        ),
      ),
    ),
  );
}

/** A line of text, and the way back to the list. */
function failure(text: string): HTMLElement[] {
  return [h('p', { class: 'error-text' }, text), h('p', {}, h('a', { href: '#/history' }, '← all runs'))];
}

export function createRunPage(el: HTMLElement, ctx: Context): Page {
  let destroyers: (() => void)[] = [];
  let shown = '';
  const clear = () => {
    for (const d of destroyers) d();
    destroyers = [];
  };
  const render = async (id: number) => {
    clear();
    el.replaceChildren(h('p', { class: 'muted' }, `Loading run ${id}…`));
    let run: RunDetail;
    try {
      run = await api.get('/runs/{id}', { path: { id } });
    } catch (e) {
      el.replaceChildren(...failure(`Run ${id}: ${(e as ApiError).reason ?? e}`));
      return;
    }
    if (shown !== String(id)) return;
    const reload = h('button', { type: 'button', 'data-act': 'reload' }, 'Reload');
    const plots = h('div', { class: 'plots', 'data-role': 'plots' }, h('p', { class: 'muted' }, 'Loading telemetry…'));
    el.replaceChildren(
      h(
        'div',
        { class: 'run-page', 'data-run': run.id },
        h(
          'div',
          { class: 'history-bar' },
          h('a', { href: '#/history' }, '← all runs'),
          h('h2', {}, `Run ${run.id} `, h('span', { class: 'run-label' }, run.label || '(no label)')),
          outcomePill(run.outcome),
          h('span', { class: 'spacer' }),
          reload,
          h(
            'a',
            {
              class: 'button',
              'data-role': 'csv',
              href: `/api/v1/runs/${run.id}/telemetry.csv`,
              download: `run-${run.id}-telemetry.csv`,
              title: 'every stored tick, the columns of docs/TELEMETRY.md',
            },
            `Download CSV (${run.ticks.toLocaleString('en')} rows)`,
          ),
          h(
            'a',
            {
              class: 'button',
              'data-role': 'parquet',
              href: `/api/v1/runs/${run.id}/telemetry.parquet`,
              download: `run-${run.id}-telemetry.parquet`,
              title: 'the same columns as the CSV, as Parquet: unknown values null, units in the metadata',
            },
            'Download Parquet',
          ),
        ),
        h(
          'div',
          { class: 'run-grid' },
          h('div', { class: 'panel' }, h('h3', {}, 'Parameters'), parametersTable(run, ctx)),
          h('div', { class: 'panel' }, h('h3', {}, 'Metrics'), metricsTable(run)),
        ),
        plots,
        h('div', { class: 'panel' }, h('h3', {}, 'Events'), eventsTable(run)),
      ),
    );
    reload.addEventListener('click', () => void render(id));
    if (run.ticks === 0) {
      plots.replaceChildren(h('p', { class: 'muted' }, 'No telemetry stored.'));
      return;
    }
    let errors: SeriesBody;
    let legs: SeriesBody;
    try {
      [errors, legs] = await Promise.all([fetchSeries(id, ERROR_COLUMNS), fetchSeries(id, LEG_COLUMNS, 1000)]);
    } catch (e) {
      plots.replaceChildren(h('p', { class: 'error-text' }, `Telemetry: ${(e as ApiError).reason ?? e}`));
      return;
    }
    if (shown !== String(id)) return;
    plots.replaceChildren();
    const sync = `run-${id}`;
    const band = (column: string, label: string, colour: string, scale: 'y' | 'y2' = 'y'): Trace => ({
      label,
      colour,
      series: errors,
      column,
      mode: 'band',
      scale,
    });
    const home = legHome(legs);
    const made = [
      plot(plots, {
        title: 'Position error (as measured) — min–max of every tick per point',
        yLabel: 'feed [mm]',
        y2Label: 'cabin [mm]',
        sync,
        rateHz: ctx.profile.control.rate_hz,
        traces: [band('feed_meas_pos_err_mm', 'feed', RUN_COLOURS[0]), band('cabin_meas_pos_err_mm', 'cabin', RUN_COLOURS[1], 'y2')],
      }),
      plot(plots, {
        title: 'Pointing error (as measured)',
        yLabel: 'feed [°]',
        y2Label: 'cabin [°]',
        sync,
        rateHz: ctx.profile.control.rate_hz,
        traces: [band('feed_meas_point_err_deg', 'feed', RUN_COLOURS[0]), band('cabin_meas_point_err_deg', 'cabin', RUN_COLOURS[1], 'y2')],
      }),
      plot(plots, {
        title: `Leg commands (solid) vs actuals (dashed), from ${home.toFixed(1)} mm — bucket midpoints`,
        yLabel: 'leg length − reference [mm]',
        sync,
        rateHz: ctx.profile.control.rate_hz,
        height: 260,
        traces: LEGS.flatMap((i): Trace[] => [
          { label: `leg ${i} cmd`, colour: LEG_COLOURS[i - 1], series: legs, column: `leg${i}_cmd_m`, mode: 'mid', factor: 1000, offset: home },
          { label: `leg ${i} act`, colour: LEG_COLOURS[i - 1], series: legs, column: `leg${i}_act_m`, mode: 'mid', factor: 1000, offset: home, dash: [4, 3] },
        ]),
      }),
    ];
    destroyers = made.map((p) => p.destroy);
  };
  return {
    show(params) {
      const id = Number(params[0]);
      shown = params[0] ?? '';
      if (!Number.isInteger(id) || id <= 0) {
        clear();
        el.replaceChildren(h('p', { class: 'error-text' }, `No such run: ${params[0] ?? ''}`));
        return;
      }
      void render(id);
    },
    hide() {
      shown = '';
      clear();
    },
  };
}

/** A common reference for the six legs, mm: the first command of leg 1, rounded. */
function legHome(legs: SeriesBody): number {
  const first = legs.columns['leg1_cmd_m']?.min.find((v) => v !== null);
  return first === null || first === undefined ? 0 : Math.round(first * 1000);
}
