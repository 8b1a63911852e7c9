// How close the Stewart legs come to one another: each leg's axis is the segment from its
// universal joint to its spherical joint, and the gap between two legs' bodies is the
// distance between their axes less one leg diameter (two radii).
// No imports but types, so tests/clearance.test.mjs can load it transpiled on its own.

import type { Vec3 } from './geometry';

const clamp01 = (x: number) => (x < 0 ? 0 : x > 1 ? 1 : x);
const dot = (a: Vec3, b: Vec3) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const sub = (a: Vec3, b: Vec3): Vec3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];

/**
 * The smallest distance between the segments p1–q1 and p2–q2.
 *
 * The points p1 + s·d1 and p2 + t·d2 (s, t in [0, 1]) are closest where the line
 * between them is normal to both directions; off the segments, one parameter is clamped
 * to its end and the other is the projection of that end, clamped again. Parallel
 * segments (and segments of zero length) leave one parameter free: it is set to an end.
 */
export function segmentDistance(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3): number {
  const d1 = sub(q1, p1);
  const d2 = sub(q2, p2);
  const r = sub(p1, p2);
  const a = dot(d1, d1);
  const e = dot(d2, d2);
  const f = dot(d2, r);
  const tiny = 1e-24;
  let s: number;
  let t: number;
  if (a <= tiny && e <= tiny) {
    s = t = 0;
  } else if (a <= tiny) {
    s = 0;
    t = clamp01(f / e);
  } else {
    const c = dot(d1, r);
    if (e <= tiny) {
      t = 0;
      s = clamp01(-c / a);
    } else {
      const b = dot(d1, d2);
      const denom = a * e - b * b;
      // Non-parallel: the closest point of the infinite lines, clamped to the first segment.
      s = denom > 1e-12 * a * e ? clamp01((b * f - c * e) / denom) : 0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = clamp01(-c / a);
      } else if (t > 1) {
        t = 1;
        s = clamp01((b - c) / a);
      }
    }
  }
  const x = p1[0] + d1[0] * s - (p2[0] + d2[0] * t);
  const y = p1[1] + d1[1] * s - (p2[1] + d2[1] * t);
  const z = p1[2] + d1[2] * s - (p2[2] + d2[2] * t);
  return Math.hypot(x, y, z);
}

/** One leg's axis: universal joint, spherical joint (global frame, m). */
export type LegAxis = [Vec3, Vec3];

export interface LegGaps {
  /** The smallest gap between two legs' bodies, mm (negative: they intersect). */
  minGapMm: number;
  /** The two legs with that gap, 0-based, the lower first. */
  pair: [number, number];
  /** Every pair's gap, mm, indexed `i * n + j` for i < j. */
  gapsMm: Float64Array;
}

/** The gap between the bodies of every two legs of diameter `legDiameterMm`. */
export function legGaps(legs: LegAxis[], legDiameterMm: number, out?: Float64Array): LegGaps {
  const n = legs.length;
  const gapsMm = out && out.length >= n * n ? out : new Float64Array(n * n);
  let minGapMm = Infinity;
  let pair: [number, number] = [0, 1];
  for (let i = 0; i < n; i++) {
    for (let j = i + 1; j < n; j++) {
      const g = segmentDistance(legs[i][0], legs[i][1], legs[j][0], legs[j][1]) * 1000 - legDiameterMm;
      gapsMm[i * n + j] = g;
      if (g < minGapMm) {
        minGapMm = g;
        pair = [i, j];
      }
    }
  }
  return { minGapMm, pair, gapsMm };
}
