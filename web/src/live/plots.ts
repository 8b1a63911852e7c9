// The live strip charts: uPlot over preallocated ring buffers, fed at the stream rate
// and redrawn at most once per animation frame by the page.

import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import type { Status, Telemetry } from '../api';
import { telemetryNumber } from '../telemetry';
import { fmt, h, setText } from '../dom';
import { Ring } from './ring';

/** Seconds of history every chart keeps. */
export const WINDOW_S = 600;
/** Samples closer than this to the previous one are skipped, so the window always fits. */
const MIN_SPACING_S = 1 / 40;
const CAPACITY = Math.ceil(WINDOW_S / MIN_SPACING_S) + 16;

/** The paper's specification: feed RMS position error and pointing error. */
export const SPEC_POSITION_MM = 4;
export const SPEC_POINTING_DEG = 0.0667;

interface SeriesSpec {
  label: string;
  color: string;
  width?: number;
  dash?: number[];
  /** The value for a snapshot; NaN when unknown. */
  value?: (t: Telemetry, s: Status) => number;
  /** A constant line (a specification). */
  constant?: number;
  /** The group buttons that show this series (none: always shown). */
  group?: string;
  digits?: number;
}

interface PlotSpec {
  id: string;
  title: string;
  unit: string;
  series: SeriesSpec[];
  /** Buttons that show one group of series; the first is the default. */
  groups?: string[];
  digits: number;
}

const num = telemetryNumber;
const diffMm = (t: Telemetry, meas: string, des: string): number => (num(t, meas) - num(t, des)) * 1e3;

const AXES = ['x', 'y', 'z'] as const;
const LEG_COLOURS = ['#58a6ff', '#3fb950', '#d29922', '#bc8cff', '#39c5cf', '#ff7b72'];
const SPEC_COLOUR = '#f0883e';
const LEGS = [1, 2, 3, 4, 5, 6];

function positionSeries(body: 'feed' | 'cabin'): SeriesSpec[] {
  const colours = body === 'feed' ? ['#58a6ff', '#3fb950', '#bc8cff', '#e6edf3'] : ['#2f5d8f', '#2b6b37', '#6b4f99', '#8b98a7'];
  return [
    ...AXES.map((a, i) => ({
      label: `${body} ${a.toUpperCase()}`,
      color: colours[i],
      group: body,
      value: (t: Telemetry) => diffMm(t, `${body}_meas_${a}_m`, `${body}_des_${a}_m`),
    })),
    { label: `${body} |e|`, color: colours[3], width: 2, group: body, value: (t: Telemetry) => num(t, `${body}_meas_pos_err_mm`) },
  ];
}

/** Leg lengths are shown in mm from each leg's first commanded length on this page. */
class LegBaseline {
  private base = new Float64Array(6).fill(NaN);
  of(t: Telemetry, leg: number): number {
    if (Number.isNaN(this.base[leg - 1])) this.base[leg - 1] = num(t, `leg${leg}_cmd_m`);
    return this.base[leg - 1];
  }
}

function specs(): PlotSpec[] {
  const legBase = new LegBaseline();
  const legMm = (t: Telemetry, leg: number, kind: 'cmd' | 'act') => (num(t, `leg${leg}_${kind}_m`) - legBase.of(t, leg)) * 1e3;
  return [
    {
      id: 'position',
      title: 'Position error, feed vs cabin',
      unit: 'mm',
      digits: 2,
      groups: ['all', 'feed', 'cabin'],
      series: [...positionSeries('feed'), ...positionSeries('cabin'), { label: 'spec 4 mm', color: SPEC_COLOUR, dash: [6, 4], constant: SPEC_POSITION_MM }],
    },
    {
      id: 'pointing',
      title: 'Pointing error',
      unit: '°',
      digits: 4,
      groups: ['all', 'feed', 'cabin'],
      series: [
        { label: 'feed', color: '#58a6ff', width: 2, group: 'feed', value: (t) => num(t, 'feed_meas_point_err_deg') },
        { label: 'cabin', color: '#8b98a7', group: 'cabin', value: (t) => num(t, 'cabin_meas_point_err_deg') },
        { label: 'spec 0.0667°', color: SPEC_COLOUR, dash: [6, 4], constant: SPEC_POINTING_DEG },
      ],
    },
    {
      id: 'legs',
      title: 'Legs, cmd vs actual',
      unit: 'mm',
      digits: 2,
      groups: ['all', ...LEGS.map(String)],
      series: LEGS.flatMap((leg) => [
        { label: `${leg} cmd`, color: LEG_COLOURS[leg - 1], group: String(leg), value: (t: Telemetry) => legMm(t, leg, 'cmd') },
        { label: `${leg} act`, color: LEG_COLOURS[leg - 1], dash: [3, 3], group: String(leg), value: (t: Telemetry) => legMm(t, leg, 'act') },
      ]),
    },
    {
      id: 'gains',
      title: 'AIPID gains per leg',
      unit: '',
      digits: 3,
      groups: ['kp', 'ki', 'kd'],
      series: (['kp', 'ki', 'kd'] as const).flatMap((g) =>
        LEGS.map((leg) => ({ label: `${g}${leg}`, color: LEG_COLOURS[leg - 1], group: g, value: (t: Telemetry) => num(t, `${g}${leg}`) })),
      ),
    },
    {
      id: 'lateness',
      title: 'Loop lateness',
      unit: 'µs',
      digits: 1,
      series: [
        { label: 'tick', color: '#58a6ff', value: (t) => num(t, 'loop_late_us') },
        { label: 'p99', color: '#d29922', width: 2, value: (_t, s) => s.loop_health.late_p99_us },
      ],
    },
  ];
}

/** One chart: its ring, its uPlot, and a legend that shows the latest values. */
class Plot {
  readonly el: HTMLElement;
  private readonly ring: Ring;
  private readonly scratch: Float64Array;
  private readonly constants: (Float64Array | null)[];
  private readonly data: uPlot.AlignedData;
  private readonly area: HTMLElement;
  private readonly readouts: HTMLElement[] = [];
  private readonly chips: HTMLElement[] = [];
  private readonly hidden: boolean[];
  private uplot: uPlot | null = null;
  private lastT = -Infinity;
  private dirty = false;
  private yRange: uPlot.Range.MinMax = [0, 1];

  constructor(private readonly spec: PlotSpec) {
    const n = spec.series.length;
    this.ring = new Ring(CAPACITY, n + 1);
    this.scratch = new Float64Array(n + 1);
    this.constants = spec.series.map((s) => (s.constant === undefined ? null : new Float64Array(CAPACITY).fill(s.constant)));
    this.data = [new Float64Array(0), ...spec.series.map(() => new Float64Array(0))];
    this.hidden = spec.series.map(() => false);
    this.area = h('div', { class: 'plot-area' });
    const legend = h('div', { class: 'plot-legend' });
    spec.series.forEach((s, i) => {
      const value = h('span', { class: 'num' }, s.constant === undefined ? '—' : '');
      const chip = h(
        'button',
        { class: 'chip', type: 'button', title: `show or hide ${s.label}`, 'data-series': s.label },
        h('i', { style: `border-color:${s.color};border-style:${s.dash ? 'dashed' : 'solid'}` }),
        s.label,
        ' ',
        value,
      );
      chip.addEventListener('click', () => this.toggle(i));
      this.readouts.push(value);
      this.chips.push(chip);
      legend.append(chip);
    });
    const head = h('div', { class: 'plot-head' }, h('h3', {}, spec.title, spec.unit ? h('span', { class: 'unit' }, ` ${spec.unit}`) : ''));
    if (spec.groups) {
      const groups = h('div', { class: 'seg', role: 'group' });
      for (const g of spec.groups) {
        const b = h('button', { type: 'button', 'data-group': g }, g);
        b.addEventListener('click', () => this.showGroup(g));
        groups.append(b);
      }
      head.append(groups);
    }
    this.el = h('div', { class: 'panel plot', id: `plot-${spec.id}`, 'data-points': 0 }, head, this.area, legend);
    if (spec.groups) this.showGroup(spec.groups[0]);
    new ResizeObserver(() => this.resize()).observe(this.area);
  }

  private showGroup(g: string): void {
    this.spec.series.forEach((s, i) => {
      this.hidden[i] = s.group !== undefined && g !== 'all' && s.group !== g;
      this.uplot?.setSeries(i + 1, { show: !this.hidden[i] });
      this.chips[i].hidden = this.hidden[i];
    });
    this.dirty = true;
    for (const b of this.el.querySelectorAll<HTMLButtonElement>('.seg button')) b.classList.toggle('active', b.dataset.group === g);
  }

  private toggle(i: number): void {
    this.hidden[i] = !this.hidden[i];
    this.chips[i].classList.toggle('off', this.hidden[i]);
    this.uplot?.setSeries(i + 1, { show: !this.hidden[i] });
    this.dirty = true;
  }

  push(tSec: number, t: Telemetry, s: Status): void {
    if (tSec - this.lastT < MIN_SPACING_S) return;
    this.lastT = tSec;
    const series = this.spec.series;
    this.scratch[0] = tSec;
    for (let i = 0; i < series.length; i++) {
      const f = series[i].value;
      this.scratch[i + 1] = f ? f(t, s) : (series[i].constant as number);
    }
    this.ring.push(this.scratch);
    this.dirty = true;
  }

  private resize(): void {
    const { width, height } = this.area.getBoundingClientRect();
    if (width < 10 || height < 10) return;
    if (!this.uplot) this.create(width, height);
    else this.uplot.setSize({ width: Math.floor(width), height: Math.floor(height) });
  }

  private create(width: number, height: number): void {
    const rootPx = parseFloat(getComputedStyle(document.documentElement).fontSize) || 14;
    const font = `${Math.round(rootPx * 0.8)}px system-ui, sans-serif`;
    const axis: uPlot.Axis = {
      stroke: '#8b98a7',
      font,
      grid: { stroke: '#232b35', width: 1 },
      ticks: { stroke: '#2b3440', width: 1 },
    };
    const digits = this.spec.digits;
    this.uplot = new uPlot(
      {
        width: Math.floor(width),
        height: Math.floor(height),
        legend: { show: false },
        cursor: { drag: { x: false, y: false }, points: { show: false } },
        // Unknown values are NaN (typed arrays hold no null): the y range is computed
        // here without them, and their runs are cut out of the lines as gaps.
        scales: { x: { time: true }, y: { range: () => this.yRange } },
        axes: [
          { ...axis, space: Math.round(rootPx * 5.5), incrs: TIME_INCRS, values: (_u, ticks) => ticks.map(timeOfDay) },
          { ...axis, size: Math.round(rootPx * 3.6), values: (_u, ticks) => ticks.map((v) => trim(v, digits)) },
        ],
        series: [
          {},
          ...this.spec.series.map((s, i) => ({
            label: s.label,
            stroke: s.color,
            width: s.width ?? 1,
            dash: s.dash,
            points: { show: false },
            show: !this.hidden[i],
            gaps: nanGaps,
          })),
        ],
      },
      this.data,
      this.area,
    );
    this.dirty = true;
  }

  /** Redraws if anything arrived since the last frame. */
  draw(): void {
    if (!this.dirty || !this.uplot) return;
    this.dirty = false;
    const n = this.ring.length;
    const data = this.data as Float64Array[];
    data[0] = this.ring.view(0);
    for (let i = 0; i < this.spec.series.length; i++) {
      const c = this.constants[i];
      data[i + 1] = c ? c.subarray(0, n) : this.ring.view(i + 1);
    }
    this.yRange = rangeOf(data, this.hidden, n);
    this.uplot.setData(this.data);
    this.el.dataset.points = String(n);
    if (n > 0) {
      for (let i = 0; i < this.readouts.length; i++)
        if (!this.constants[i]) setText(this.readouts[i], fmt(data[i + 1][n - 1], this.spec.series[i].digits ?? this.spec.digits));
    }
  }
}

/** The y range of the shown series, NaN left out, with a little room. */
function rangeOf(data: Float64Array[], hidden: boolean[], n: number): uPlot.Range.MinMax {
  let lo = Infinity;
  let hi = -Infinity;
  for (let s = 1; s < data.length; s++) {
    if (hidden[s - 1]) continue;
    const d = data[s];
    for (let i = 0; i < n; i++) {
      const v = d[i];
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
  }
  if (lo > hi) return [0, 1];
  const pad = hi > lo ? (hi - lo) * 0.08 : Math.abs(hi) * 0.1 || 1;
  return [lo - pad, hi + pad];
}

/** Runs of NaN become gaps in the line, like uPlot's nulls. */
const nanGaps: uPlot.Series.GapsRefiner = (u, seriesIdx, idx0, idx1, gaps) => {
  const xs = u.data[0] as Float64Array;
  const ys = u.data[seriesIdx] as Float64Array;
  for (let i = idx0; i <= idx1; i++) {
    if (!Number.isNaN(ys[i])) continue;
    const from = i;
    while (i + 1 <= idx1 && Number.isNaN(ys[i + 1])) i++;
    const a = u.valToPos(xs[Math.max(from - 1, 0)], 'x', true);
    const b = u.valToPos(xs[Math.min(i + 1, xs.length - 1)], 'x', true);
    gaps.push([Math.round(a), Math.round(b)]);
  }
  return gaps;
};

/** Time-axis steps, s: whole seconds and up, so every label reads hh:mm:ss. */
const TIME_INCRS = [1, 2, 5, 10, 15, 30, 60, 120, 300, 600];

function timeOfDay(s: number): string {
  return new Date(s * 1000).toLocaleTimeString([], { hour12: false });
}

function trim(v: number, digits: number): string {
  const a = Math.abs(v);
  return a !== 0 && a < 10 ** -digits ? v.toExponential(1) : String(+v.toFixed(digits));
}

/** Every live chart. */
export class Plots {
  readonly el: HTMLElement;
  private readonly plots: Plot[];

  constructor() {
    this.plots = specs().map((s) => new Plot(s));
    this.el = h('div', { class: 'plots' }, ...this.plots.map((p) => p.el));
  }

  push(tSec: number, t: Telemetry, s: Status): void {
    for (const p of this.plots) p.push(tSec, t, s);
  }

  draw(): void {
    for (const p of this.plots) p.draw();
  }
}
