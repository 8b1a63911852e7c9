// The machine's geometry for the 3D view, in the global frame (X north, Y west, Z up;
// metres). Joints, cable anchors and attachments are the control core's own, from
// `GET /machine`; the site (dish, focal surface, latitude) and the weights the cables'
// sag is drawn from come from the profile, which `/machine` does not repeat.

import type { MachineDoc, Profile, Telemetry } from '../api';
import { telemetryNumber } from '../telemetry';

export type Vec3 = [number, number, number];
/** Unit quaternion (w, x, y, z). */
export type Quat = [number, number, number, number];
export interface Pose {
  p: Vec3;
  q: Quat;
}

const DEG = Math.PI / 180;
const G = 9.81;

export interface Machine {
  curvatureRadius: number;
  focalRadius: number;
  latitude: number;
  aperture: number;
  rimHeight: number;
  /** Cable anchors on the towers, global frame. */
  anchors: Vec3[];
  /** Cable attachment points, cabin frame. */
  attachments: Vec3[];
  /** The rings the attachments sit on (radius and height in the cabin frame). */
  attachmentRings: { radius: number; height: number }[];
  /** Universal joints, cabin frame (z = 0: the base-joint plane, the cabin floor). */
  base: Vec3[];
  /** Spherical joints, feed-platform frame. */
  platform: Vec3[];
  platformRadius: number;
  cabinRadius: number;
  legDiameterMm: number;
  minClearanceMm: number;
  /** Rope weight, N/m. */
  cableWeight: number;
  /** Cabin with platform, N. */
  suspendedWeight: number;
}

const vec = (v: readonly number[]): Vec3 => [v[0], v[1], v[2]];

/** The distinct (radius, height) of points about the z axis, to a millimetre. */
function rings(points: Vec3[]): { radius: number; height: number }[] {
  const out: { radius: number; height: number }[] = [];
  for (const p of points) {
    const radius = Math.hypot(p[0], p[1]);
    if (!out.some((r) => Math.abs(r.radius - radius) < 1e-3 && Math.abs(r.height - p[2]) < 1e-3)) out.push({ radius, height: p[2] });
  }
  return out;
}

/** What of the profile the scene reads; the rest comes from `GET /machine`. */
export interface SceneProfile {
  site: Pick<Profile['site'], 'curvature_radius_m' | 'focal_ratio' | 'latitude_deg'>;
  cables: Pick<Profile['cables'], 'linear_density_kg_m'>;
  cabin: Pick<Profile['cabin'], 'mass_kg' | 'platform_mass_kg'>;
}

export function machine(profile: SceneProfile, doc: MachineDoc): Machine {
  const { site, cables, cabin } = profile;
  const rc = site.curvature_radius_m;
  const anchors = doc.cables.anchors_m.map(vec);
  const attachments = doc.cables.attachments_m.map(vec);
  const platform = doc.stewart.platform_joints_m.map(vec);
  // The towers stand on the dish's rim, where the anchors are.
  const aperture = Math.max(...anchors.map((a) => Math.hypot(a[0], a[1])));
  return {
    curvatureRadius: rc,
    focalRadius: site.focal_ratio * rc,
    latitude: site.latitude_deg * DEG,
    aperture,
    rimHeight: rc - Math.sqrt(Math.max(rc * rc - aperture * aperture, 0)),
    anchors,
    attachments,
    attachmentRings: rings(attachments),
    base: doc.stewart.base_joints_m.map(vec),
    platform,
    platformRadius: Math.max(...platform.map((p) => Math.hypot(p[0], p[1]))),
    cabinRadius: doc.cabin.shell_radius_m,
    legDiameterMm: doc.stewart.leg_diameter_mm,
    minClearanceMm: doc.stewart.min_clearance_mm,
    cableWeight: cables.linear_density_kg_m * G,
    suspendedWeight: (cabin.mass_kg + cabin.platform_mass_kg) * G,
  };
}

/** A pose column group of a telemetry sample (`<name>_x_m` … `<name>_qz`), or null. */
export function poseOf(t: Telemetry, name: string): Pose | null {
  const v = (s: string) => telemetryNumber(t, `${name}_${s}`);
  const p = [v('x_m'), v('y_m'), v('z_m')];
  const q = [v('qw'), v('qx'), v('qy'), v('qz')];
  if ([...p, ...q].some((x) => !Number.isFinite(x))) return null;
  return { p: p as Vec3, q: q as Quat };
}

/** q · v · q⁻¹ + p: a point of a body frame in the global frame. */
export function apply(pose: Pose, v: Vec3): Vec3 {
  const [w, x, y, z] = pose.q;
  // t = 2 q_v × v; v' = v + w t + q_v × t
  const tx = 2 * (y * v[2] - z * v[1]);
  const ty = 2 * (z * v[0] - x * v[2]);
  const tz = 2 * (x * v[1] - y * v[0]);
  return [v[0] + w * tx + (y * tz - z * ty) + pose.p[0], v[1] + w * ty + (z * tx - x * tz) + pose.p[1], v[2] + w * tz + (x * ty - y * tx) + pose.p[2]];
}

/**
 * Points along one sagging cable from its anchor to its attachment point.
 *
 * An approximation, not the controller's elastic catenary: the parabola of a cable with
 * the horizontal tension its share of the suspended weight gives (the weight split
 * evenly over six cables, each carrying it along its chord), sag w·l²/(8·H) at
 * mid-span below the chord. At the 50 m model's ~0.5 kN that is 0.2–0.3 m, as the
 * plant's true catenaries sag (docs/SIMULATOR.md) — drawn to scale, not exaggerated.
 */
export function cableCurve(m: Machine, anchor: Vec3, end: Vec3, n: number, out: Float32Array): void {
  const dx = anchor[0] - end[0];
  const dy = anchor[1] - end[1];
  const dz = anchor[2] - end[2];
  const horizontal = Math.hypot(dx, dy);
  const chord = Math.hypot(horizontal, dz);
  const sinRise = chord > 0 ? Math.abs(dz) / chord : 1;
  const tension = m.suspendedWeight / 6 / Math.max(sinRise, 0.05);
  const hTension = tension * (chord > 0 ? horizontal / chord : 0);
  const sag = hTension > 0 ? Math.min((m.cableWeight * horizontal * horizontal) / (8 * hTension), chord / 4) : 0;
  for (let i = 0; i < n; i++) {
    const s = i / (n - 1);
    out[3 * i] = end[0] + s * dx;
    out[3 * i + 1] = end[1] + s * dy;
    out[3 * i + 2] = end[2] + s * dz - 4 * sag * s * (1 - s);
  }
}

/** The unit vector to a source at declination σ and hour angle H (docs/TELEMETRY.md, Conventions). */
export function sourceDirection(latitude: number, declination: number, hourAngle: number): Vec3 {
  const [sf, cf] = [Math.sin(latitude), Math.cos(latitude)];
  const [ss, cs] = [Math.sin(declination), Math.cos(declination)];
  return [cf * ss - sf * cs * Math.cos(hourAngle), cs * Math.sin(hourAngle), sf * ss + cf * cs * Math.cos(hourAngle)];
}

/** The feed's position for a source direction: p = O' − 0.533·r_c·u. */
export function feedPosition(m: Machine, u: Vec3): Vec3 {
  return [-m.focalRadius * u[0], -m.focalRadius * u[1], m.curvatureRadius - m.focalRadius * u[2]];
}

/**
 * The declination of the source a desired feed position points at: u = (O' − p)/|O' − p|,
 * and sin σ = cos φ·u_x + sin φ·u_z (the first and third components of §2's u combined).
 */
export function declinationOf(m: Machine, p: Vec3): number {
  const d: Vec3 = [-p[0], -p[1], m.curvatureRadius - p[2]];
  const r = Math.hypot(...d);
  const sinDec = Math.cos(m.latitude) * (d[0] / r) + Math.sin(m.latitude) * (d[2] / r);
  return Math.asin(Math.max(-1, Math.min(1, sinDec)));
}
