// Where the beam has pointed on the sky during the run: the apparent right ascension and
// declination pointed at (`ra_app_deg`, `dec_app_deg` of the stream's samples), drawn as
// offsets from the run's first place on its track — east to the left, as the sky is
// seen — so a map's rows, an on-off's two positions and a drift's line across the sky
// appear as the observer planned them. An hour-angle track has no clock, so no sky
// place: the panel says so.

import type { Status, Telemetry } from '../api';
import { telemetryNumber } from '../telemetry';
import { h, setText } from '../dom';
import { Ring } from './ring';

/** Points kept: a run of more than 5 h at the stream's rate keeps its latest. */
const CAPACITY = 40_000;
const ARCMIN_PER_DEG = 60;

export class SkyPath {
  readonly el: HTMLElement;
  private readonly canvas = h('canvas', { id: 'sky-path-canvas', width: 320, height: 240 });
  private readonly note = h('p', { class: 'note', id: 'sky-path-note' });
  private readonly ring = new Ring(CAPACITY, 2);
  private run: number | null = null;
  private origin: { ra: number; dec: number } | null = null;
  private changed = true;

  constructor() {
    this.el = h('div', { class: 'panel sky-path', id: 'sky-path' }, h('h3', {}, 'Sky path'), this.canvas, this.note);
    this.el.dataset.points = '0';
  }

  /** Adds the sample's place pointed at to the path of its run. */
  push(t: Telemetry, s: Status): void {
    const run = s.run_id ?? null;
    // A new run starts a new path; the last one's stays up after it ends.
    if (run !== null && run !== this.run) {
      this.run = run;
      this.origin = null;
      this.ring.clear();
      this.changed = true;
    }
    const ra = telemetryNumber(t, 'ra_app_deg');
    const dec = telemetryNumber(t, 'dec_app_deg');
    // On the track only: the approach and settling before it point at no place yet.
    if (run === null || !(telemetryNumber(t, 't_s') >= 0) || !Number.isFinite(ra) || !Number.isFinite(dec)) return;
    this.origin ??= { ra, dec };
    // Right ascension offsets wrap at 0°/360°; Δα·cos δ is the offset on the sky.
    const dRa = ((ra - this.origin.ra + 540) % 360) - 180;
    this.ring.push([dRa * Math.cos((this.origin.dec * Math.PI) / 180) * ARCMIN_PER_DEG, (dec - this.origin.dec) * ARCMIN_PER_DEG]);
    this.changed = true;
  }

  /** Redraws when a point came (called once per frame at most). */
  draw(): void {
    if (!this.changed) return;
    this.changed = false;
    const x = this.ring.view(0);
    const y = this.ring.view(1);
    const n = x.length;
    this.el.dataset.points = String(n);
    const ctx = this.canvas.getContext('2d');
    if (!ctx) return;
    const { width: w, height: hgt } = this.canvas;
    ctx.clearRect(0, 0, w, hgt);
    if (n === 0 || !this.origin) {
      setText(this.note, this.run === null ? 'no run' : 'no sky place yet (an hour-angle track has none: it has no clock)');
      delete this.el.dataset.spanX;
      delete this.el.dataset.spanY;
      return;
    }
    let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
    for (let i = 0; i < n; i++) {
      x0 = Math.min(x0, x[i]);
      x1 = Math.max(x1, x[i]);
      y0 = Math.min(y0, y[i]);
      y1 = Math.max(y1, y[i]);
    }
    this.el.dataset.spanX = (x1 - x0).toFixed(3);
    this.el.dataset.spanY = (y1 - y0).toFixed(3);
    // One scale for both axes (the sky is not stretched), at least 1′ across.
    const span = Math.max(x1 - x0, y1 - y0, 1) * 1.15;
    const [cx, cy] = [(x0 + x1) / 2, (y0 + y1) / 2];
    const scale = Math.min(w, hgt) / span;
    // East (positive Δα) to the left.
    const px = (v: number) => w / 2 - (v - cx) * scale;
    const py = (v: number) => hgt / 2 - (v - cy) * scale;
    const style = getComputedStyle(this.el);
    ctx.strokeStyle = style.getPropertyValue('--line').trim() || '#555';
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(px(0), 0);
    ctx.lineTo(px(0), hgt);
    ctx.moveTo(0, py(0));
    ctx.lineTo(w, py(0));
    ctx.stroke();
    ctx.strokeStyle = style.getPropertyValue('--accent').trim() || '#4aa3ff';
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(px(x[0]), py(y[0]));
    for (let i = 1; i < n; i++) ctx.lineTo(px(x[i]), py(y[i]));
    ctx.stroke();
    ctx.fillStyle = ctx.strokeStyle;
    ctx.beginPath();
    ctx.arc(px(x[n - 1]), py(y[n - 1]), 3, 0, 2 * Math.PI);
    ctx.fill();
    setText(
      this.note,
      `from RA ${this.origin.ra.toFixed(4)}°, Dec ${this.origin.dec.toFixed(4)}° (apparent, CIO-based): now ` +
        `Δα·cos δ ${x[n - 1].toFixed(2)}′, Δδ ${y[n - 1].toFixed(2)}′ · across ${(x1 - x0).toFixed(2)}′ × ${(y1 - y0).toFixed(2)}′ · east left`,
    );
  }
}
