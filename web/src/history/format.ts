// How runs read on the page: times, durations, metrics with their units.

import type { GainsSettings, Metrics, Profile, RunParameters, RunRecord, Stat } from '../api';

export function startTime(ms: number): string {
  const d = new Date(ms);
  const p = (n: number) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

/** What of the profile the run pages read. */
export type RateOf = { control: Pick<Profile['control'], 'rate_hz'> };

/** The run's recorded time (stored ticks over the control rate). */
export function duration(run: Pick<RunRecord, 'ticks'>, profile: RateOf): string {
  const s = run.ticks / profile.control.rate_hz;
  if (s < 60) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  return `${m} min ${Math.round(s - 60 * m)
    .toString()
    .padStart(2, '0')} s`;
}

export function fixed(v: number | null | undefined, digits: number): string {
  return v === null || v === undefined || !Number.isFinite(v) ? '—' : v.toFixed(digits);
}

/** A metric of the summary by name, or null. A run recorded by an older console may lack
 * one, or have none. */
export function stat(metrics: Partial<Metrics> | null, name: keyof Metrics): Stat | null {
  const s = metrics?.[name];
  return s && !Array.isArray(s) ? s : null;
}

/** The paper's specification: feed RMS position error < 4 mm, pointing < 0.0667°. */
export const SPEC = { position_mm: 4, pointing_deg: 0.0667 };

/** The track as requested; a run recorded by an older console may lack a field. */
export function trackText(run: { parameters: Partial<RunParameters> }): string {
  const p = run.parameters;
  const speed = p.feed_speed_mm_s === null || p.feed_speed_mm_s === undefined ? 'sidereal' : `${p.feed_speed_mm_s} mm/s`;
  return `σ ${fixed(p.declination_deg, 1)}°, H ${fixed(p.hour_angle_start_deg, 2)}° → ${fixed(p.hour_angle_end_deg, 2)}°, ${speed}`;
}

/** The legs' initial gains: once when all six agree, else leg by leg. */
export function initialGainsText(initial: GainsSettings['initial']): string {
  const text = (k: GainsSettings['initial'][number]) => `kp ${k.kp} · ki ${k.ki_per_s} /s · kd ${k.kd_s} s`;
  const each = initial.map(text);
  return each.every((t) => t === each[0]) ? each[0] : each.map((t, i) => `leg ${i + 1}: ${t}`).join('; ');
}
