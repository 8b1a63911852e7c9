// The stored runs as the console returns them (server/recorder/src/store.rs,
// server/sim/src/metrics.rs), typed by hand: the OpenAPI document names `GET /runs` and
// `GET /runs/{id}` but gives no schema for their answers. `api.ts` stops compiling when
// it does, so that these give way to the generated types.

/** RMS and maximum of one error channel (null: no value, e.g. no tick). */
export interface Stat {
  rms: number | null;
  max: number | null;
}

/** A finished run's summary metrics, mm and deg. */
export interface Metrics {
  feed_true_pos_err_mm?: Stat;
  feed_true_point_err_deg?: Stat;
  feed_meas_pos_err_mm?: Stat;
  feed_meas_point_err_deg?: Stat;
  feed_true_err_xyz_mm?: Stat[];
  cabin_true_pos_err_mm?: Stat;
  cabin_true_point_err_deg?: Stat;
  cabin_true_err_xyz_mm?: Stat[];
  prediction_pos_err_mm?: Stat;
  prediction_angle_err_deg?: Stat;
}

export interface RunRecord {
  id: number;
  label: string;
  /** The observation as requested. */
  parameters: {
    declination_deg?: number;
    hour_angle_start_deg?: number;
    hour_angle_end_deg?: number;
    feed_speed_mm_s?: number | null;
    predictor?: string;
    supervisor?: boolean;
    [k: string]: unknown;
  };
  profile: string;
  gains: Record<string, unknown>;
  started_at_ms: number;
  ended_at_ms: number | null;
  /** running, completed, stopped, faulted or aborted (a newer console may add more). */
  outcome: string;
  metrics: Metrics | null;
  ticks: number;
  telemetry_bytes: number;
}

export interface EventRecord {
  id: number;
  t_s: number | null;
  at_ms: number;
  kind: string;
  /** info, warning, alarm or fault. */
  severity: string;
  message: string;
  details: Record<string, unknown>;
}

export interface RunDetail extends RunRecord {
  events: EventRecord[];
}

export interface RunsPage {
  runs: RunRecord[];
  total: number;
  offset: number;
  limit: number;
}
