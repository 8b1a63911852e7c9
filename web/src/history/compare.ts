// #/compare/ID,ID,…: two or more runs overlaid on the same axes (time from each run's
// start) and their metrics side by side, with each run's difference from the first —
// the way the paper sets the system with supervision against the one without.

import { api, ApiError, type RunDetail, type SeriesBody } from '../api';
import type { Context, Page } from '../context';
import { h } from '../dom';
import { duration, fixed, stat, trackText } from './format';
import { outcomePill } from './outcome';
import { fetchSeries, plot, RUN_COLOURS, type Trace } from './plots';
import { ERROR_COLUMNS, METRIC_ROWS } from './run';

function delta(v: number | null | undefined, first: number | null | undefined, digits: number): HTMLElement {
  if (v === null || v === undefined || first === null || first === undefined || !Number.isFinite(v) || !Number.isFinite(first))
    return h('td', { class: 'num' }, '—');
  const d = v - first;
  const pct = first !== 0 ? ` (${d >= 0 ? '+' : ''}${((100 * d) / first).toFixed(1)} %)` : '';
  const sign = d > 0 ? 'worse' : d < 0 ? 'better' : 'same';
  return h('td', { class: 'num delta', 'data-sign': sign }, `${d >= 0 ? '+' : ''}${d.toFixed(digits)}${pct}`);
}

function table(runs: RunDetail[], ctx: Context): HTMLElement {
  const head = runs.flatMap((r, i) => {
    const name = h('th', { class: 'num' }, h('span', { class: 'swatch', style: `--c:${RUN_COLOURS[i % RUN_COLOURS.length]}` }), `run ${r.id} ${r.label || ''}`);
    return i === 0 ? [name] : [name, h('th', { class: 'num' }, `Δ vs run ${runs[0].id}`)];
  });
  const textRow = (what: string, f: (r: RunDetail) => Node | string) =>
    h('tr', {}, h('td', {}, what), ...runs.flatMap((r, i) => [h('td', { class: 'num' }, f(r)), i ? h('td') : null]));
  const p = (r: RunDetail) => r.parameters ?? {};
  const rows = [
    textRow('outcome', (r) => outcomePill(r.outcome)),
    textRow('track', (r) => trackText(r)),
    textRow('predictor', (r) => p(r).predictor ?? '—'),
    textRow('supervisor', (r) => (p(r).supervisor === undefined ? '—' : p(r).supervisor ? 'on' : 'off')),
    textRow('recorded', (r) => duration(r, ctx.profile)),
  ];
  for (const m of METRIC_ROWS) {
    for (const which of ['rms', 'max'] as const) {
      const vals = runs.map((r) => stat(r.metrics, m.key)?.[which]);
      rows.push(
        h(
          'tr',
          { 'data-metric': `${m.key}.${which}` },
          h('td', {}, `${m.what}, ${which === 'rms' ? 'RMS' : 'max'} [${m.unit}]`),
          ...vals.flatMap((v, i) => [h('td', { class: 'num' }, fixed(v, m.digits)), i ? delta(v, vals[0], m.digits) : null]),
        ),
      );
    }
  }
  return h('table', { class: 'compare-table' }, h('thead', {}, h('tr', {}, h('th'), ...head)), h('tbody', {}, ...rows));
}

/** A line of text, and the way back to the list. */
function failure(text: string): HTMLElement[] {
  return [h('p', { class: 'error-text' }, text), h('p', {}, h('a', { href: '#/history' }, '← all runs'))];
}

export function createComparePage(el: HTMLElement, ctx: Context): Page {
  let destroyers: (() => void)[] = [];
  let shown = '';
  const clear = () => {
    for (const d of destroyers) d();
    destroyers = [];
  };
  const render = async (key: string, ids: number[]) => {
    clear();
    el.replaceChildren(h('p', { class: 'muted' }, `Loading runs ${ids.join(', ')}…`));
    let runs: RunDetail[];
    let series: SeriesBody[];
    try {
      runs = await Promise.all(ids.map((id) => api.get('/runs/{id}', { path: { id } })));
      series = await Promise.all(ids.map((id) => fetchSeries(id, ERROR_COLUMNS, 1500)));
    } catch (e) {
      el.replaceChildren(...failure(String((e as ApiError).reason ?? e)));
      return;
    }
    if (shown !== key) return;
    const plots = h('div', { class: 'plots', 'data-role': 'plots' });
    const links = runs.flatMap((r, i) => [i ? ' · ' : null, h('a', { href: `#/runs/${r.id}` }, `run ${r.id}`)]);
    el.replaceChildren(
      h(
        'div',
        { class: 'compare-page', 'data-runs': ids.join(',') },
        h('div', { class: 'history-bar' }, h('a', { href: '#/history' }, '← all runs'), h('h2', {}, 'Compare ', ...links)),
        h('div', { class: 'panel' }, h('h3', {}, `Metrics — difference against run ${runs[0].id} (negative: smaller error)`), table(runs, ctx)),
        plots,
      ),
    );
    const traces = (column: string): Trace[] =>
      runs.map((r, i) => ({
        label: `run ${r.id}${r.label ? ` ${r.label}` : ''}`,
        colour: RUN_COLOURS[i % RUN_COLOURS.length],
        series: series[i],
        column,
        mode: 'band',
      }));
    const sync = `compare-${key}`;
    destroyers = [
      plot(plots, {
        title: 'Feed position error (as measured) — min–max per point',
        yLabel: '[mm]',
        sync,
        rateHz: ctx.profile.control.rate_hz,
        traces: traces('feed_meas_pos_err_mm'),
      }),
      plot(plots, {
        title: 'Feed pointing error (as measured)',
        yLabel: '[°]',
        sync,
        rateHz: ctx.profile.control.rate_hz,
        traces: traces('feed_meas_point_err_deg'),
      }),
      plot(plots, {
        title: 'Cabin position error (as measured)',
        yLabel: '[mm]',
        sync,
        rateHz: ctx.profile.control.rate_hz,
        traces: traces('cabin_meas_pos_err_mm'),
      }),
    ].map((p) => p.destroy);
  };
  return {
    show(params) {
      const key = params[0] ?? '';
      shown = key;
      const ids = key.split(',').map(Number);
      if (ids.length < 2 || ids.some((id) => !Number.isInteger(id) || id <= 0) || new Set(ids).size !== ids.length) {
        clear();
        el.replaceChildren(...failure(`Compare needs two or more different run ids, e.g. #/compare/3,4 (got “${key}”).`));
        return;
      }
      void render(key, ids);
    },
    hide() {
      shown = '';
      clear();
    },
  };
}
