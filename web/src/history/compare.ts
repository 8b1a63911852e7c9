// #/compare/ID,ID,…: two or more runs overlaid on the same axes (time from each run's
// start) and their metrics side by side, with each run's difference from the first —
// the way the paper sets the system with supervision against the one without.

import { api, ApiError, type SeriesBody } from '../api';
import type { Context, Page } from '../context';
import { duration, esc, rateHz, fixed, outcomePill, stat, trackText } from './format';
import { fetchSeries, plot, RUN_COLOURS, type Trace } from './plots';
import { ERROR_COLUMNS, METRIC_ROWS } from './run';
import type { RunDetail } from './types';

function delta(v: number | null | undefined, first: number | null | undefined, digits: number): string {
  if (v === null || v === undefined || first === null || first === undefined || !Number.isFinite(v) || !Number.isFinite(first)) return '<td class="num">—</td>';
  const d = v - first;
  const pct = first !== 0 ? ` (${d >= 0 ? '+' : ''}${((100 * d) / first).toFixed(1)} %)` : '';
  const sign = d > 0 ? 'worse' : d < 0 ? 'better' : 'same';
  return `<td class="num delta" data-sign="${sign}">${d >= 0 ? '+' : ''}${d.toFixed(digits)}${pct}</td>`;
}

function table(runs: RunDetail[], ctx: Context): string {
  const head = runs
    .map((r, i) => {
      const name = `<span class="swatch" style="--c:${RUN_COLOURS[i % RUN_COLOURS.length]}"></span>run ${r.id} ${esc(r.label || '')}`;
      return i === 0 ? `<th class="num">${name}</th>` : `<th class="num">${name}</th><th class="num">Δ vs run ${runs[0].id}</th>`;
    })
    .join('');
  const textRow = (what: string, f: (r: RunDetail) => string) =>
    `<tr><td>${what}</td>${runs.map((r, i) => `<td class="num">${f(r)}</td>${i ? '<td></td>' : ''}`).join('')}</tr>`;
  const p = (r: RunDetail) => r.parameters ?? {};
  const rows = [
    textRow('outcome', (r) => outcomePill(r.outcome)),
    textRow('track', (r) => esc(trackText(r))),
    textRow('predictor', (r) => esc(p(r).predictor ?? '—')),
    textRow('supervisor', (r) => (p(r).supervisor === undefined ? '—' : p(r).supervisor ? 'on' : 'off')),
    textRow('recorded', (r) => duration(r, ctx.profile)),
  ];
  for (const m of METRIC_ROWS) {
    for (const which of ['rms', 'max'] as const) {
      const vals = runs.map((r) => stat(r.metrics, m.key)?.[which]);
      rows.push(
        `<tr data-metric="${m.key}.${which}"><td>${m.what}, ${which === 'rms' ? 'RMS' : 'max'} [${m.unit}]</td>${vals
          .map((v, i) => `<td class="num">${fixed(v, m.digits)}</td>${i ? delta(v, vals[0], m.digits) : ''}`)
          .join('')}</tr>`,
      );
    }
  }
  return `<table class="compare-table"><thead><tr><th></th>${head}</tr></thead><tbody>${rows.join('')}</tbody></table>`;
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
    el.innerHTML = `<p class="muted">Loading runs ${ids.join(', ')}…</p>`;
    let runs: RunDetail[];
    let series: SeriesBody[];
    try {
      runs = await Promise.all(ids.map((id) => api.get('/runs/{id}', { path: { id } })));
      series = await Promise.all(ids.map((id) => fetchSeries(id, ERROR_COLUMNS, 1500)));
    } catch (e) {
      el.innerHTML = `<p class="error-text">${esc((e as ApiError).reason ?? e)}</p><p><a href="#/history">← all runs</a></p>`;
      return;
    }
    if (shown !== key) return;
    el.innerHTML = `
      <div class="compare-page" data-runs="${ids.join(',')}">
        <div class="history-bar">
          <a href="#/history">← all runs</a>
          <h2>Compare ${runs.map((r) => `<a href="#/runs/${r.id}">run ${r.id}</a>`).join(' · ')}</h2>
        </div>
        <div class="panel"><h3>Metrics — difference against run ${runs[0].id} (negative: smaller error)</h3>${table(runs, ctx)}</div>
        <div class="plots" data-role="plots"></div>
      </div>`;
    const plots = el.querySelector<HTMLElement>('[data-role="plots"]')!;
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
      plot(plots, { title: 'Feed position error (true) — min–max per point', yLabel: '[mm]', sync, rateHz: rateHz(ctx.profile), traces: traces('feed_pos_err_mm') }),
      plot(plots, { title: 'Feed pointing error (true)', yLabel: '[°]', sync, rateHz: rateHz(ctx.profile), traces: traces('feed_point_err_deg') }),
      plot(plots, { title: 'Cabin position error', yLabel: '[mm]', sync, rateHz: rateHz(ctx.profile), traces: traces('cabin_pos_err_mm') }),
    ].map((p) => p.destroy);
  };
  return {
    show(params) {
      const key = params[0] ?? '';
      shown = key;
      const ids = key.split(',').map(Number);
      if (ids.length < 2 || ids.some((id) => !Number.isInteger(id) || id <= 0) || new Set(ids).size !== ids.length) {
        clear();
        el.innerHTML = `<p class="error-text">Compare needs two or more different run ids, e.g. #/compare/3,4 (got “${esc(key)}”).</p><p><a href="#/history">← all runs</a></p>`;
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
