// How runs read on the page: times, durations, metrics with their units.

import type { Profile } from '../api';
import { profileTable } from '../profile';
import type { Metrics, RunRecord, Stat } from './types';

export function startTime(ms: number): string {
  const d = new Date(ms);
  const p = (n: number) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

/** Control ticks per second, from the profile. */
export function rateHz(profile: Profile): number {
  const r = profileTable(profile, 'control').rate_hz;
  return typeof r === 'number' && r > 0 ? r : 1000;
}

/** The run's recorded time (stored ticks over the control rate). */
export function duration(run: RunRecord, profile: Profile): string {
  const s = run.ticks / rateHz(profile);
  if (s < 60) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  return `${m} min ${Math.round(s - 60 * m)
    .toString()
    .padStart(2, '0')} s`;
}

export function fixed(v: number | null | undefined, digits: number): string {
  return v === null || v === undefined || !Number.isFinite(v) ? '—' : v.toFixed(digits);
}

/** A metric of the summary by name, or null. */
export function stat(metrics: Metrics | null, name: keyof Metrics): Stat | null {
  const s = metrics?.[name];
  return s && !Array.isArray(s) ? s : null;
}

/** The paper's specification: feed RMS position error < 4 mm, pointing < 0.0667°. */
export const SPEC = { position_mm: 4, pointing_deg: 0.0667 };

export function trackText(run: RunRecord): string {
  const p = run.parameters ?? {};
  const speed = p.feed_speed_mm_s === null || p.feed_speed_mm_s === undefined ? 'sidereal' : `${p.feed_speed_mm_s} mm/s`;
  return `σ ${fixed(p.declination_deg, 1)}°, H ${fixed(p.hour_angle_start_deg, 2)}° → ${fixed(p.hour_angle_end_deg, 2)}°, ${speed}`;
}
