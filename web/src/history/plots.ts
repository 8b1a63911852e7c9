// Stored telemetry plotted with uPlot from the decimated series endpoint: each column
// as the band between its per-bucket min and max (so every tick's extremes show), or as
// the bucket's midpoint where a band would only clutter (leg lengths).

import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { api, type SeriesBody } from '../api';
import { h } from '../dom';

export const RUN_COLOURS = ['#58a6ff', '#f0883e', '#3fb950', '#d2a8ff', '#ff7b72', '#e3b341'];

export function fetchSeries(id: number, columns: string[], points = 2000): Promise<SeriesBody> {
  return api.get('/runs/{id}/series', { path: { id }, query: { columns: columns.join(','), points } });
}

/** One line (or band) of a plot. */
export interface Trace {
  label: string;
  colour: string;
  series: SeriesBody;
  column: string;
  /** `band`: min–max envelope; `mid`: the middle of each bucket's range. */
  mode: 'band' | 'mid';
  /** Multiplies the column's values (e.g. 1000: m → mm). */
  factor?: number;
  /** Subtracted after scaling (e.g. a leg's home length). */
  offset?: number;
  scale?: 'y' | 'y2';
  dash?: number[];
}

export interface PlotSpec {
  title: string;
  yLabel: string;
  y2Label?: string;
  traces: Trace[];
  /** Control ticks per second (the profile's), for the time axis. */
  rateHz: number;
  /** Cursors of plots with the same key move together. */
  sync?: string;
  height?: number;
}

function alpha(hex: string, a: number): string {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${(n >> 16) & 255}, ${(n >> 8) & 255}, ${n & 255}, ${a})`;
}

// Only keys that are set: uPlot takes an explicit `undefined` over its default.
const axis = (label: string, scale: string, side: 1 | 2 | 3): uPlot.Axis => ({
  label,
  scale,
  side,
  stroke: '#8b98a7',
  grid: { stroke: '#232b35', width: 1, show: side !== 1 },
  ticks: { stroke: '#2b3440', width: 1 },
  labelSize: 18,
  size: side === 2 ? 44 : 64,
});

/** A plot in a panel of its own; resizes with its container. Returns the panel. */
export function plot(host: HTMLElement, spec: PlotSpec): { el: HTMLElement; destroy: () => void } {
  const target = h('div', { class: 'plot-host' });
  const panel = h('div', { class: 'panel plot-panel' }, h('h3', {}, spec.title), target);
  host.appendChild(panel);

  // One table per distinct series body (a run), joined on time from the run's start.
  const tables: uPlot.AlignedData[] = [];
  const bodies: SeriesBody[] = [];
  const seriesOpts: uPlot.Series[] = [{ label: 't [s]', value: (_u, v) => (v === null ? '—' : v.toFixed(3)) }];
  const bands: uPlot.Band[] = [];
  // x: track time, so runs line up at their track's start whatever their approach took.
  // A run whose stored clock is not monotonic falls back to time by tick count.
  const tableOf = (s: SeriesBody) => {
    let i = bodies.indexOf(s);
    if (i < 0) {
      bodies.push(s);
      const monotonic = s.t_s.every((t, j) => j === 0 || t >= s.t_s[j - 1]);
      const first = s.first_tick[0] ?? 0;
      tables.push([monotonic ? s.t_s : s.first_tick.map((k) => (k - first) / spec.rateHz)]);
      i = bodies.length - 1;
    }
    return tables[i] as (number | null | undefined)[][];
  };
  const placed: { table: number; column: number }[] = [];
  for (const tr of spec.traces) {
    const table = tableOf(tr.series);
    const env = tr.series.columns[tr.column] ?? { min: [], max: [] };
    const k = tr.factor ?? 1;
    const off = tr.offset ?? 0;
    const f = (v: number | null) => (v === null ? null : v * k - off);
    const common: uPlot.Series = { scale: tr.scale ?? 'y', stroke: tr.colour, width: 1.25, spanGaps: true };
    if (tr.dash) common.dash = tr.dash;
    const fmt = (_u: uPlot, v: number | null) => (v === null || v === undefined ? '—' : v.toPrecision(4));
    if (tr.mode === 'band') {
      table.push(env.max.map(f));
      placed.push({ table: bodies.indexOf(tr.series), column: table.length - 1 });
      seriesOpts.push({ ...common, label: `${tr.label} max`, value: fmt });
      table.push(env.min.map(f));
      placed.push({ table: bodies.indexOf(tr.series), column: table.length - 1 });
      seriesOpts.push({ ...common, label: `${tr.label} min`, width: 0.75, value: fmt });
      bands.push({ series: [seriesOpts.length - 2, seriesOpts.length - 1], fill: alpha(tr.colour, 0.25) });
    } else {
      table.push(env.min.map((lo, i) => (lo === null || env.max[i] === null ? null : f((lo + env.max[i]) / 2))));
      placed.push({ table: bodies.indexOf(tr.series), column: table.length - 1 });
      seriesOpts.push({ ...common, label: tr.label, value: fmt });
    }
  }
  // uPlot.join appends each table's columns in table order; the series were declared in
  // trace order, so map them through their (table, column) place.
  const joined = tables.length === 1 ? tables[0] : uPlot.join(tables);
  const offsets: number[] = [];
  let acc = 1;
  for (const t of tables) {
    offsets.push(acc);
    acc += t.length - 1;
  }
  const data: uPlot.AlignedData = [joined[0], ...placed.map((p) => joined[offsets[p.table] + p.column - 1])];

  const axes = [axis('track time [s] (negative: approach and settling)', 'x', 2), axis(spec.yLabel, 'y', 3)];
  if (spec.y2Label) axes.push(axis(spec.y2Label, 'y2', 1));
  const opts: uPlot.Options = {
    width: Math.max(target.clientWidth, 300),
    height: spec.height ?? 220,
    series: seriesOpts,
    bands,
    axes,
    scales: { x: { time: false } },
    cursor: spec.sync ? { sync: { key: spec.sync } } : {},
    legend: { live: true },
  };
  const u = new uPlot(opts, data, target);
  panel.dataset.points = String(data[0].length);
  panel.dataset.series = seriesOpts
    .slice(1)
    .map((s) => (typeof s.label === 'string' ? s.label : ''))
    .join('|');
  const observer = new ResizeObserver(() => {
    const w = target.clientWidth;
    if (w > 0 && Math.abs(w - u.width) > 1) u.setSize({ width: w, height: opts.height });
  });
  observer.observe(target);
  return {
    el: panel,
    destroy() {
      observer.disconnect();
      u.destroy();
      panel.remove();
    },
  };
}
