// The console's REST API under /api/v1: typed calls signed with the session's token,
// and errors that carry the server's own reason so the page can show it as it is.

import { token } from './session';

export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly reason: string,
  ) {
    super(reason);
  }
}

async function call<T>(method: string, path: string, body?: unknown): Promise<T> {
  const init: RequestInit = { method, headers: {} };
  const t = token();
  if (t) (init.headers as Record<string, string>).authorization = `Bearer ${t}`;
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    (init.headers as Record<string, string>)['content-type'] = 'application/json';
  }
  let response: Response;
  try {
    response = await fetch(`/api/v1${path}`, init);
  } catch (e) {
    throw new ApiError(0, `the console does not answer (${(e as Error).message})`);
  }
  const text = await response.text();
  if (!response.ok) {
    let reason = text || response.statusText;
    try {
      const parsed = JSON.parse(text) as { error?: string };
      if (parsed.error) reason = parsed.error;
    } catch {
      // A plain-text reason is shown as it came.
    }
    if (response.status === 401) window.dispatchEvent(new CustomEvent('feedtrack:unauthorized', { detail: reason }));
    throw new ApiError(response.status, reason);
  }
  return (text ? JSON.parse(text) : undefined) as T;
}

export const api = {
  get: <T>(path: string) => call<T>('GET', path),
  post: <T>(path: string, body?: unknown) => call<T>('POST', path, body ?? {}),
  put: <T>(path: string, body: unknown) => call<T>('PUT', path, body),
  del: <T>(path: string) => call<T>('DELETE', path),
};

/** `GET /status` and the `status` part of every stream snapshot. */
export interface Status {
  mode: 'idle' | 'tracking' | 'stopping' | 'fault' | 'estopped' | string;
  run_id: number | null;
  fault: string | null;
  hour_angle_deg: number | null;
  feed_pos_err_mm: number | null;
  feed_point_err_deg: number | null;
  cabin_pos_err_mm: number | null;
  cabin_point_err_deg: number | null;
  simulated: boolean;
  loop_health: {
    ticks: number;
    missed_deadlines: number;
    telemetry_dropped: number;
    late_p50_us: number;
    late_p99_us: number;
    late_max_us: number;
  };
}

/** One telemetry sample keyed by the columns of DESIGN.md §6 (null: unknown). */
export type Telemetry = Record<string, number | null>;

/** A stream event (`kind` names it; the other fields depend on the kind). */
export interface StreamEvent {
  kind: string;
  tick?: number;
  [field: string]: unknown;
}

export type StreamMessage =
  | { type: 'status'; status: Status; telemetry: Telemetry | null }
  | { type: 'event'; event: StreamEvent };

export interface Health {
  status: string;
  version: string;
  profile: string;
  simulated: boolean;
  uptime_s: number;
}

/** `GET /profile`: the loaded hardware profile as its TOML tables. */
export type Profile = Record<string, any>;

type Xyz = [number, number, number];

/** `GET /machine`: the machine as the control core resolved it from the profile (m,
 * unless a name says mm or deg). Stewart joints and legs in the order legs 1–6. */
export interface MachineDoc {
  profile: string;
  frames: { global: string; cabin: string; platform: string };
  stewart: {
    pairing: string;
    /** Universal joints, cabin frame. */
    base_joints_m: Xyz[];
    /** Spherical joints, feed-platform frame. */
    platform_joints_m: Xyz[];
    /** The platform's centre at home, cabin frame. */
    home_m: Xyz;
    home_leg_length_m: number;
    min_leg_length_m: number;
    max_leg_length_m: number;
    workspace_radius_m: number;
    task_tilt_deg: number;
    leg_diameter_mm: number;
    min_clearance_mm: number;
    universal_joint_limit_deg: number;
    spherical_joint_limit_deg: number;
    home_gap_mm: number;
    /** 1-based leg numbers. */
    home_closest_legs: [number, number];
    home_condition_number: number;
    task_space: {
      buildable: boolean;
      refusal: string | null;
      min_gap_mm: number;
      max_universal_deg: number;
      max_spherical_deg: number;
      max_stroke_used: number;
    };
  };
  cables: {
    /** Global frame. */
    anchors_m: Xyz[];
    /** Cabin frame. */
    attachments_m: Xyz[];
    diameter_mm: number;
  };
  cabin: { shell_radius_m: number };
  tracker: { station_m: Xyz; rated_range_m: number };
}

/** One direction of `GET /workspace`'s map. */
export interface WorkspacePoint {
  zenith_deg: number;
  /** From north towards east (the global frame's y points west). */
  azimuth_deg: number;
  /** The feed's position for that direction, global frame. */
  feed_m: Xyz;
  feasible: boolean;
  /** The limit with the least margin (a name of `limits`). */
  limiting: string;
  margin: number;
  margins: Record<string, number | null>;
}

/** `GET /workspace`: which source directions the machine can serve, and why not. */
export interface WorkspaceMap {
  profile: string;
  max_zenith_deg: number;
  zenith_step_deg: number;
  azimuth_step_deg: number;
  limits: string[];
  points: WorkspacePoint[];
  feasible_points: number;
  paper_track: { hour_angle_deg: number; zenith_deg: number; azimuth_deg: number }[];
}

export const getMachine = () => api.get<MachineDoc>('/machine');
/** About a second on the console's first request (it computes the map then). */
export const getWorkspace = () => api.get<WorkspaceMap>('/workspace');
