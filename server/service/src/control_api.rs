//! Observations and the loop's modes: `GET /status`, `POST /observations`,
//! `POST /observations/stop`, `POST /estop`, `POST /faults/reset`.

use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use axum::http::StatusCode;
use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::predictor::PredictorKind;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{ApiError, AppState};
use feedtrack_control::trajectory::Track;
use feedtrack_recorder::{NewRun, Outcome};
use feedtrack_rt::{Refusal, RequestError, StartRequest};
use feedtrack_sim::{
    HourAngleObservation, Observation, OnOffObservation, OtfObservation, SourceMode,
    SourceObservation,
};
use feedtrack_sky::{Catalogue, UtcInstant};

/// Seconds the loop runs at a track's start before the track's clock starts.
const SETTLE_S: f64 = 5.0;

/// An observing mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ObservingMode {
    /// A declination over an hour-angle range (the paper's experiment): the
    /// `declination_deg` and `hour_angle_*` fields.
    #[default]
    HourAngle,
    /// Follow `source` from `start_utc` for `duration_s`.
    Track,
    /// Hold the feed from `start_utc` for `duration_s` where `source` is at `drift_utc`
    /// (default: the middle of the hold), the sky drifting through the beam.
    Drift,
    /// Follow `source` and the offset position of `on_off` in turn from `start_utc`,
    /// for its cycles.
    OnOff,
    /// Map about `source` on the fly from `start_utc`: the raster of `otf`, for as long
    /// as it takes.
    Otf,
}

/// A source: ICRS coordinates at J2000.0, or a catalogue name (`GET /sources`).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SourceSpec {
    /// A catalogue name or alias, instead of `ra_deg` and `dec_deg`.
    pub name: Option<String>,
    /// ICRS right ascension, deg, in [0, 360).
    pub ra_deg: Option<f64>,
    /// ICRS declination, deg, in [−90, 90].
    pub dec_deg: Option<f64>,
    /// Proper motion μα* = μα cos δ, mas per Julian year (default 0).
    pub pm_ra_cosdec_mas_per_yr: Option<f64>,
    /// Proper motion μδ, mas per Julian year (default 0).
    pub pm_dec_mas_per_yr: Option<f64>,
}

/// `POST /observations`: what to observe.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StartObservation {
    /// `hour-angle` (default), `track`, `drift`, `on-off` or `otf`.
    #[serde(default)]
    pub mode: ObservingMode,
    /// `hour-angle`: source declination, deg (−90…90).
    pub declination_deg: Option<f64>,
    /// `hour-angle`: hour angle at the start, deg (−180…180, positive west).
    pub hour_angle_start_deg: Option<f64>,
    /// `hour-angle`: hour angle at the end, deg.
    pub hour_angle_end_deg: Option<f64>,
    /// `hour-angle`: feed speed along the focal surface, mm/s; absent: the sidereal rate.
    pub feed_speed_mm_s: Option<f64>,
    /// `track`, `drift`, `on-off`, `otf`: the source.
    pub source: Option<SourceSpec>,
    /// `track`, `drift`, `on-off`, `otf`: track time 0, ISO 8601 UTC
    /// (`2026-12-21T22:00:00Z`), or `now` (the default): as soon as the approach and the
    /// settling allow.
    pub start_utc: Option<String>,
    /// `track`, `drift`: how long, s (at most 12 h; `on-off` lasts its cycles, `otf` its
    /// map).
    pub duration_s: Option<f64>,
    /// `on-off`: the off position and the times.
    pub on_off: Option<OnOffObservation>,
    /// `otf`: the map.
    pub otf: Option<OtfObservation>,
    /// `drift`: when the source is where the feed is held, ISO 8601 UTC; absent: the
    /// middle of the hold.
    pub drift_utc: Option<String>,
    /// `track`, `drift`, `on-off`, `otf`: UT1 − UTC, s, from IERS Bulletin A (default 0:
    /// up to 13.5″ of hour angle off).
    pub ut1_minus_utc_s: Option<f64>,
    /// "kalman", "paper", "finite-difference" or "none"; absent: the profile's.
    pub predictor: Option<String>,
    /// The AIPID supervisor on or off; absent: the profile's.
    pub supervisor: Option<bool>,
    /// A label for the run list.
    pub label: Option<String>,
}

/// What a run stores of its observation (`parameters` of `GET /runs/{id}`): the track as
/// requested, and the predictor and supervisor resolved against the profile. For a
/// source, the declination and hour angles are its apparent place at the track's start
/// and end.
#[derive(Debug, Serialize, ToSchema)]
pub struct RunParameters {
    /// `hour-angle`, `track`, `drift`, `on-off` or `otf`.
    pub mode: &'static str,
    /// Source declination, deg.
    pub declination_deg: f64,
    /// Hour angle at the start, deg.
    pub hour_angle_start_deg: f64,
    /// Hour angle at the end, deg.
    pub hour_angle_end_deg: f64,
    /// Feed speed along the focal surface, mm/s; `null`: the sidereal rate (or a
    /// source's own motion).
    #[schema(required = true)]
    pub feed_speed_mm_s: Option<f64>,
    /// `track`, `drift`, `on-off`, `otf`: the source as observed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<feedtrack_sim::SourceObservation>,
    /// The predictor that ran: kalman, paper, finite-difference or none.
    pub predictor: &'static str,
    /// Whether the AIPID supervisor ran.
    pub supervisor: bool,
}

/// The longest a start may lie ahead, s.
const MAX_START_AHEAD_S: f64 = 86_400.0;

/// Time between the start's computation and the loop's taking it, s: the command's way
/// through the queue and the preparation of the track, with room to spare.
const START_MARGIN_S: f64 = 1.0;

/// The hour-angle observation of `req`, or what is missing or out of place.
fn hour_angle_of(req: &StartObservation) -> Result<HourAngleObservation, ApiError> {
    for (field, given) in [
        ("source", req.source.is_some()),
        ("start_utc", req.start_utc.is_some()),
        ("duration_s", req.duration_s.is_some()),
        ("drift_utc", req.drift_utc.is_some()),
        ("on_off", req.on_off.is_some()),
        ("otf", req.otf.is_some()),
        ("ut1_minus_utc_s", req.ut1_minus_utc_s.is_some()),
    ] {
        if given {
            return Err(ApiError::Unprocessable(format!(
                "{field} is for mode track, drift, on-off or otf, not hour-angle"
            )));
        }
    }
    let need = |field: &str, v: Option<f64>| {
        v.ok_or_else(|| ApiError::Unprocessable(format!("mode hour-angle needs {field}")))
    };
    Ok(HourAngleObservation {
        declination_deg: need("declination_deg", req.declination_deg)?,
        hour_angle_start_deg: need("hour_angle_start_deg", req.hour_angle_start_deg)?,
        hour_angle_end_deg: need("hour_angle_end_deg", req.hour_angle_end_deg)?,
        feed_speed_mm_s: req.feed_speed_mm_s,
    })
}

/// The source observation of `req` starting at `start_utc`, or what is missing or out
/// of place.
fn source_of(
    req: &StartObservation,
    mode: SourceMode,
    start_utc: String,
) -> Result<SourceObservation, ApiError> {
    for (field, given) in [
        ("declination_deg", req.declination_deg.is_some()),
        ("hour_angle_start_deg", req.hour_angle_start_deg.is_some()),
        ("hour_angle_end_deg", req.hour_angle_end_deg.is_some()),
        ("feed_speed_mm_s", req.feed_speed_mm_s.is_some()),
    ] {
        if given {
            return Err(ApiError::Unprocessable(format!(
                "{field} is for mode hour-angle, not {}",
                mode.name()
            )));
        }
    }
    let bad = |m: String| ApiError::Unprocessable(m);
    let spec = req
        .source
        .as_ref()
        .ok_or_else(|| bad(format!("mode {} needs source", mode.name())))?;
    let (source_name, ra_deg, dec_deg) = match (&spec.name, spec.ra_deg, spec.dec_deg) {
        (Some(name), None, None) => {
            let entry = Catalogue::builtin()
                .lookup(name)
                .map_err(|e| bad(e.to_string()))?;
            (
                Some(entry.name.clone()),
                entry.source.ra_deg(),
                entry.source.dec_deg(),
            )
        }
        (None, Some(ra), Some(dec)) => (None, ra, dec),
        _ => {
            return Err(bad("source: give either name, or ra_deg and dec_deg".into()));
        }
    };
    Ok(SourceObservation {
        mode,
        source_name,
        ra_deg,
        dec_deg,
        pm_ra_cosdec_mas_per_yr: spec.pm_ra_cosdec_mas_per_yr.unwrap_or(0.0),
        pm_dec_mas_per_yr: spec.pm_dec_mas_per_yr.unwrap_or(0.0),
        start_utc,
        duration_s: duration_of(req, mode)?,
        drift_utc: req.drift_utc.clone(),
        on_off: req.on_off,
        otf: req.otf,
        ut1_minus_utc_s: req.ut1_minus_utc_s.unwrap_or(0.0),
    })
}

/// How long the source observation of `req` lasts, s: its `duration_s`, or the length
/// of its on-off pattern or its map, which it must then not give; or what is missing
/// or out of place.
fn duration_of(req: &StartObservation, mode: SourceMode) -> Result<f64, ApiError> {
    let bad = |m: String| ApiError::Unprocessable(m);
    for (field, of, given) in [
        ("on_off", SourceMode::OnOff, req.on_off.is_some()),
        ("otf", SourceMode::Otf, req.otf.is_some()),
    ] {
        if given && of != mode {
            return Err(bad(format!(
                "{field} is for mode {}, not {}",
                of.name(),
                mode.name()
            )));
        }
        if !given && of == mode {
            return Err(bad(format!("mode {} needs {field}", mode.name())));
        }
    }
    let pattern_s = match (&req.on_off, &req.otf) {
        (Some(on_off), _) => Some((on_off.duration_s(), "its cycles")),
        (_, Some(otf)) => Some((otf.duration_s().map_err(|e| bad(e.to_string()))?, "its map")),
        (None, None) => None,
    };
    match (pattern_s, req.duration_s) {
        (Some((_, lasts)), Some(_)) => Err(bad(format!(
            "duration_s is not for mode {}: it lasts {lasts}",
            mode.name()
        ))),
        (Some((pattern_s, _)), None) => Ok(pattern_s),
        (None, d) => d.ok_or_else(|| bad(format!("mode {} needs duration_s", mode.name()))),
    }
}

/// `201` answer of `POST /observations`.
#[derive(Debug, Serialize, ToSchema)]
pub struct Started {
    /// The new run's id.
    pub run_id: u64,
}

/// `GET /status`.
#[derive(Debug, Serialize, ToSchema)]
pub struct StatusBody {
    /// idle, tracking, stopping, fault or estopped.
    pub mode: &'static str,
    /// The run in progress, if any.
    pub run_id: Option<u64>,
    /// The latched fault, if any.
    pub fault: Option<String>,
    /// Hour angle of the source now, deg (absent when idle).
    pub hour_angle_deg: Option<f64>,
    /// Feed position error (measured), mm.
    pub feed_meas_pos_err_mm: Option<f64>,
    /// Feed pointing error (measured), deg.
    pub feed_meas_point_err_deg: Option<f64>,
    /// Cabin position error (measured), mm.
    pub cabin_meas_pos_err_mm: Option<f64>,
    /// Cabin pointing error (measured), deg.
    pub cabin_meas_point_err_deg: Option<f64>,
    /// The overall alarm state rolled up from every active, unshelved alarm: ok,
    /// warning, alarm or fault (`GET /alarms` lists them).
    pub alarm_state: &'static str,
    /// Whether any device is simulated.
    pub simulated: bool,
    /// The loop's health.
    pub loop_health: LoopHealth,
}

/// The real-time loop's counters.
#[derive(Debug, Serialize, ToSchema)]
pub struct LoopHealth {
    /// Ticks done.
    pub ticks: u64,
    /// Ticks more than one period late.
    pub missed_deadlines: u64,
    /// Telemetry samples the loop dropped because its queue was full.
    pub telemetry_dropped: u64,
    /// Lateness percentiles, µs.
    pub late_p50_us: f64,
    /// 99th percentile of lateness, µs.
    pub late_p99_us: f64,
    /// Largest lateness, µs.
    pub late_max_us: f64,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The loop's mode, run, errors and health.
#[utoipa::path(get, path = "/status", tag = "control", responses((status = OK, description = "Mode, run, track and the loop's health", body = StatusBody)))]
async fn status(State(state): State<AppState>) -> Json<StatusBody> {
    Json(status_body(&state))
}

/// The device bus: each node's link (silence, messages refused as stale or
/// reordered, restarts, clock offset and round trip) and the tracker's latencies.
#[utoipa::path(get, path = "/bus", tag = "control", responses(
    (status = OK, description = "Each device node's link and the tracker's latencies", body = feedtrack_rt::bus_report::BusReport),
    (status = NOT_FOUND, description = "The devices are not on a bus (the drivers are `sim`)", body = super::error::ErrorBody),
))]
async fn bus(
    State(state): State<AppState>,
) -> Result<Json<feedtrack_rt::bus_report::BusReport>, ApiError> {
    let rt = &state.rt;
    let stats = rt.bus().ok_or_else(|| {
        ApiError::NotFound("the devices are not on a bus: the profile's drivers are sim".into())
    })?;
    let now_s = rt.counters().ticks as f64 * rt.controller_config().period_s;
    Ok(Json(stats.report(now_s)))
}

/// The status as `GET /status` and the stream show it.
pub(super) fn status_body(state: &AppState) -> StatusBody {
    status_body_of(state, &state.rt.status())
}

/// The status body for a status the caller already read from the loop.
pub(super) fn status_body_of(state: &AppState, status: &feedtrack_rt::Status) -> StatusBody {
    let rt = &state.rt;
    let counters = rt.counters();
    let lateness = rt.lateness();
    let s = status.sample;
    let tracking = status.run_id.is_some();
    let pick = |f: fn(&feedtrack_control::telemetry::TelemetrySample) -> f64| {
        s.as_ref().filter(|_| tracking).and_then(|s| finite(f(s)))
    };
    StatusBody {
        mode: status.mode.name(),
        run_id: status.run_id,
        fault: status.fault.map(|f| f.to_string()),
        hour_angle_deg: pick(|s| s.hour_angle_rad.to_degrees()),
        feed_meas_pos_err_mm: pick(|s| s.feed_pos_err_m * 1e3),
        feed_meas_point_err_deg: pick(|s| s.feed_point_err_rad.to_degrees()),
        cabin_meas_pos_err_mm: pick(|s| s.cabin_pos_err_m * 1e3),
        cabin_meas_point_err_deg: pick(|s| s.cabin_point_err_rad.to_degrees()),
        alarm_state: state.pumped.alarms().overall().name(),
        simulated: state.profile.drivers.any_sim(),
        loop_health: LoopHealth {
            ticks: counters.ticks,
            missed_deadlines: counters.missed_deadlines,
            telemetry_dropped: counters.telemetry_dropped,
            late_p50_us: lateness.p50_us,
            late_p99_us: lateness.p99_us,
            late_max_us: lateness.max_us,
        },
    }
}

fn refused(e: RequestError) -> ApiError {
    match e {
        RequestError::Refused(
            r @ (Refusal::NotIdle { .. }
            | Refusal::NotTracking { .. }
            | Refusal::NothingToReset { .. }
            | Refusal::StopInProgress
            | Refusal::CausePersists(_)
            | Refusal::TrackerStale
            | Refusal::LinkLost(_)
            | Refusal::LegsMoved { .. }),
        ) => ApiError::Conflict(r.to_string()),
        RequestError::Refused(r) => ApiError::Unprocessable(r.to_string()),
        other => loop_unavailable(other),
    }
}

/// A command the loop did not answer: withdrawn unacted, or the loop gone, are a 503
/// saying so; a reply lost after the loop took it (its outcome unknown) a 500.
pub(super) fn loop_unavailable(e: RequestError) -> ApiError {
    match e {
        RequestError::Withdrawn(_)
        | RequestError::LoopEnded
        | RequestError::QueueFull
        | RequestError::EStopUnconfirmed(_) => ApiError::Unavailable(e.to_string()),
        other => ApiError::Internal(anyhow::anyhow!("{other}")),
    }
}

/// Runs a loop command off the async runtime (it waits a few ticks for the reply).
async fn command(
    state: &AppState,
    f: impl FnOnce(&feedtrack_rt::RtHandle) -> Result<(), RequestError> + Send + 'static,
) -> Result<(), ApiError> {
    let rt = state.rt.clone();
    tokio::task::spawn_blocking(move || f(&rt))
        .await
        .map_err(|e| ApiError::Internal(e.into()))?
        .map_err(refused)
}

/// Starts an observation: the track is checked against the cable workspace and the
/// winches before anything moves.
#[utoipa::path(post, path = "/observations", tag = "control", request_body = StartObservation,
    responses((status = CREATED, description = "Started; the new run's id", body = Started), (status = 400, description = "malformed JSON or unknown field"),
        (status = 409, description = "an observation is running or the loop cannot start"),
        (status = 422, description = "an unreachable or malformed track")))]
async fn start_observation(
    State(state): State<AppState>,
    body: Result<Json<StartObservation>, JsonRejection>,
) -> Result<(StatusCode, Json<Started>), ApiError> {
    let Json(req) = body.map_err(ApiError::from)?;
    let run_id = start(&state, &req).await?;
    tracing::info!(
        run_id,
        label = req.label.as_deref().unwrap_or(""),
        "observation started"
    );
    Ok((StatusCode::CREATED, Json(Started { run_id })))
}

/// The controller's configuration for `req`: the profile's, with the gains in force and
/// the predictor and supervisor `req` chooses; and those gains.
fn config_of(
    state: &AppState,
    req: &StartObservation,
) -> Result<(ControllerConfig, feedtrack_rt::GainSet), ApiError> {
    let mut config = *state.rt.controller_config();
    if let Some(name) = &req.predictor {
        config.predictor = PredictorKind::from_name(name).ok_or_else(|| {
            ApiError::Unprocessable(format!(
                "unknown predictor {name:?}; expected kalman, paper, finite-difference or none"
            ))
        })?;
    }
    let gains = *state.gains.lock().expect("no panic holds the lock");
    gains.apply_to(&mut config);
    if let Some(on) = req.supervisor {
        config.supervisor.enabled = on;
    }
    Ok((config, gains))
}

/// What `req` would do, checked as a start checks it but without starting: its track
/// (preflighted) and the loop's start request for it. The schedule checks its entries
/// with it.
pub(super) async fn check(
    state: &AppState,
    req: &StartObservation,
) -> Result<(Track, StartRequest), ApiError> {
    let (config, _) = config_of(state, req)?;
    let (_, track, prepared) = prepare(state, req, config).await?;
    Ok((track, prepared))
}

/// `req`'s track preflighted at its `start_utc`, and the loop's start request for it,
/// without the start's rules of time (passed, too soon, too far ahead): the schedule's
/// runner tells an entry's lead from it, and leaves its timing to its own rules.
pub(super) async fn preflight(
    state: &AppState,
    req: &StartObservation,
) -> Result<(Track, StartRequest), ApiError> {
    let (config, _) = config_of(state, req)?;
    let observation = match source_mode(req.mode) {
        None => Observation::HourAngle(hour_angle_of(req)?),
        Some(mode) => {
            let start_utc = req.start_utc.clone().ok_or_else(|| {
                ApiError::Unprocessable(format!("mode {} needs start_utc", mode.name()))
            })?;
            Observation::Source(source_of(req, mode, start_utc)?)
        }
    };
    let (_, track, prepared, _) = prepare_track(state, config, observation).await?;
    Ok((track, prepared))
}

/// The source mode of `mode`; `None`: `hour-angle`, which has no source.
fn source_mode(mode: ObservingMode) -> Option<SourceMode> {
    match mode {
        ObservingMode::HourAngle => None,
        ObservingMode::Track => Some(SourceMode::Track),
        ObservingMode::Drift => Some(SourceMode::Drift),
        ObservingMode::OnOff => Some(SourceMode::OnOff),
        ObservingMode::Otf => Some(SourceMode::Otf),
    }
}

/// Starts the observation `req` describes, as `POST /observations` does: preflighted,
/// its run created before the loop takes it. The new run's id.
pub(super) async fn start(state: &AppState, req: &StartObservation) -> Result<u64, ApiError> {
    let (config, gains) = config_of(state, req)?;
    let (observation, track, mut prepared) = prepare(state, req, config).await?;
    let new_run = NewRun {
        label: req.label.clone().unwrap_or_default(),
        parameters: serde_json::to_value(RunParameters {
            mode: observation.mode_name(),
            declination_deg: track.declination_rad().to_degrees(),
            hour_angle_start_deg: track.hour_angle_start_rad().to_degrees(),
            hour_angle_end_deg: track.hour_angle_end_rad().to_degrees(),
            feed_speed_mm_s: match &observation {
                Observation::HourAngle(o) => o.feed_speed_mm_s,
                Observation::Source(_) => None,
            },
            source: match observation {
                Observation::HourAngle(_) => None,
                Observation::Source(o) => Some(o),
            },
            predictor: config.predictor.name(),
            supervisor: config.supervisor.enabled,
        })
        .map_err(|e| ApiError::Internal(e.into()))?,
        profile: state.profile.name.clone(),
        gains: super::gain_settings::gains_json(&feedtrack_rt::GainSet {
            supervisor: config.supervisor,
            ..gains
        }),
    };
    // The run exists in the database before its first sample can arrive.
    let run_id = state
        .recorder
        .create_run(new_run)
        .await
        .map_err(|e| ApiError::Internal(e.into()))?;
    prepared.run_id = run_id as u64;
    if let Err(e) = command(state, move |rt| rt.start(prepared)).await {
        // Refused by the loop: the run never happened.
        let closed = state
            .recorder
            .finish_run(run_id, Outcome::Stopped, serde_json::json!({}))
            .await;
        if let Err(why) = state.store.delete_run(run_id).await {
            tracing::error!(
                run_id,
                ?closed,
                "a refused start left its run behind: {why}"
            );
        }
        return Err(e);
    }
    Ok(run_id as u64)
}

/// `observation`'s track, preflighted, the loop's start request for it and how long
/// after it is handed over its track time 0 comes at the earliest (s); off the async
/// runtime (the preflight samples the whole track).
async fn prepare_track(
    state: &AppState,
    config: ControllerConfig,
    observation: Observation,
) -> Result<(Observation, Track, StartRequest, f64), ApiError> {
    let rt = state.rt.clone();
    let site = rt.site();
    tokio::task::spawn_blocking(move || {
        let track = observation.track(site)?;
        let prepared = rt.prepare_start(0, config, track, SETTLE_S)?;
        let lead_s = rt.lead_s(&prepared);
        anyhow::Ok((observation, track, prepared, lead_s))
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))?
    .map_err(|e| ApiError::Unprocessable(format!("{e:#}")))
}

/// The observation `req` describes, its track and the loop's start request: preflighted,
/// and for a source its start fixed on the clock — `now` as the approach and settling
/// allow, a given `start_utc` refused when they do not allow it.
async fn prepare(
    state: &AppState,
    req: &StartObservation,
    config: ControllerConfig,
) -> Result<(Observation, Track, StartRequest), ApiError> {
    let Some(mode) = source_mode(req.mode) else {
        let observation = Observation::HourAngle(hour_angle_of(req)?);
        let (observation, track, prepared, _) = prepare_track(state, config, observation).await?;
        return Ok((observation, track, prepared));
    };
    let clock = |e: feedtrack_sky::TimeError| ApiError::Internal(anyhow::anyhow!("the clock: {e}"));
    let now = UtcInstant::now().map_err(clock)?;
    match req.start_utc.as_deref() {
        None | Some("now") => {
            // The start depends on the approach, and the approach on where the start
            // is: a first track at the earliest thinkable start gives the approach, the
            // second starts when it will have ended.
            let first = now.plus_s(SETTLE_S + START_MARGIN_S);
            let source = source_of(req, mode, first.to_iso())?;
            let (_, _, _, lead_s) = prepare_source(state, config, source, first).await?;
            let start = UtcInstant::now()
                .map_err(clock)?
                .plus_s((lead_s + START_MARGIN_S).ceil());
            let observation = Observation::Source(source_of(req, mode, start.to_iso())?);
            let (observation, track, prepared, _) =
                prepare_track(state, config, observation).await?;
            Ok((observation, track, prepared))
        }
        Some(text) => {
            let start = UtcInstant::parse_iso(text).map_err(|e| {
                ApiError::Unprocessable(format!(
                    "start_utc {text:?} is not an ISO 8601 UTC instant (YYYY-MM-DDTHH:MM:SSZ) or now: {e}"
                ))
            })?;
            let ahead_s = start.seconds_since(now);
            if ahead_s < 0.0 {
                return Err(ApiError::Unprocessable(format!(
                    "start_utc {text} has passed (it is {} now); give now or a later start",
                    now.to_iso()
                )));
            }
            if ahead_s > MAX_START_AHEAD_S {
                return Err(ApiError::Unprocessable(format!(
                    "start_utc {text} is more than 24 h ahead"
                )));
            }
            let source = source_of(req, mode, text.to_string())?;
            let (observation, track, prepared, lead_s) =
                prepare_source(state, config, source, start).await?;
            if ahead_s < lead_s + START_MARGIN_S {
                let earliest = now.plus_s((lead_s + START_MARGIN_S).ceil());
                return Err(ApiError::Unprocessable(format!(
                    "start_utc {text} is too soon: the approach and the settling take {lead_s:.1} s, so the earliest start is {} (or give now)",
                    earliest.to_iso()
                )));
            }
            Ok((observation, track, prepared))
        }
    }
}

/// [`prepare_track`] of a source observation starting at `start`; a refusal says when
/// the source is next in the workspace for the observation's length, so the observer
/// knows when to try again.
async fn prepare_source(
    state: &AppState,
    config: ControllerConfig,
    source: SourceObservation,
    start: UtcInstant,
) -> Result<(Observation, Track, StartRequest, f64), ApiError> {
    let (ra_deg, dec_deg, duration_s) = (source.ra_deg, source.dec_deg, source.duration_s);
    let why = match prepare_track(state, config, Observation::Source(source)).await {
        Err(ApiError::Unprocessable(why)) => why,
        other => return other,
    };
    let profile = state.profile.clone();
    let found = tokio::task::spawn_blocking(move || {
        let source = feedtrack_sky::IcrsSource::from_deg(ra_deg, dec_deg)?;
        super::sky_api::next_window(&profile, source, start, duration_s)
    })
    .await;
    let why = match found {
        Ok(Ok(Some((from, to)))) => format!(
            "{why}; the source is next inside the workspace for {duration_s:.0} s from {} to {} (UTC)",
            from.to_iso(),
            to.to_iso()
        ),
        Ok(Ok(None)) => format!(
            "{why}; the source is not inside the workspace for {duration_s:.0} s on that UTC day or the next"
        ),
        Ok(Err(e)) => {
            tracing::warn!("the next window of a refused start: {e:#}");
            why
        }
        Err(e) => {
            tracing::warn!("the next window of a refused start: {e}");
            why
        }
    };
    Err(ApiError::Unprocessable(why))
}

/// A controlled stop of the running observation.
#[utoipa::path(post, path = "/observations/stop", tag = "control",
    responses((status = OK, description = "A controlled stop has begun"), (status = 409, description = "no observation is running")))]
async fn stop_observation(State(state): State<AppState>) -> Result<StatusCode, ApiError> {
    command(&state, |rt| rt.stop()).await?;
    Ok(StatusCode::OK)
}

/// E-stop: the commands freeze at once; only a fault reset leaves it. It reaches the
/// loop through an atomic, not the command queue: no lock, no queue behind a command in
/// flight, no database (its token comes from memory, its audit row is queued).
#[utoipa::path(post, path = "/estop", tag = "control", responses((status = OK, description = "The loop has E-stopped: its commands are frozen"),
    (status = 503, description = "the loop has not confirmed the E-stop within 2 s (it acts on the next tick it runs), or it has ended", body = super::error::ErrorBody)))]
async fn estop(State(state): State<AppState>) -> Result<StatusCode, ApiError> {
    let rt = &state.rt;
    let number = rt.request_estop();
    let asked = std::time::Instant::now();
    while !rt.estop_done(number) {
        if !rt.is_running() {
            return Err(loop_unavailable(RequestError::LoopEnded));
        }
        if asked.elapsed() > feedtrack_rt::handle::DEFAULT_REPLY_TIMEOUT {
            return Err(loop_unavailable(RequestError::EStopUnconfirmed(
                feedtrack_rt::handle::DEFAULT_REPLY_TIMEOUT,
            )));
        }
        tokio::time::sleep(std::time::Duration::from_micros(250)).await;
    }
    Ok(StatusCode::OK)
}

/// Clears a latched fault or an E-stop once its cause is gone.
#[utoipa::path(post, path = "/faults/reset", tag = "control",
    responses((status = OK, description = "The fault or E-stop is cleared"), (status = 409, description = "nothing to reset, or the cause persists")))]
async fn reset(State(state): State<AppState>) -> Result<StatusCode, ApiError> {
    command(&state, |rt| rt.reset()).await?;
    Ok(StatusCode::OK)
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(status))
        .routes(routes!(bus))
        .routes(routes!(start_observation))
        .routes(routes!(stop_observation))
        .routes(routes!(estop))
        .routes(routes!(reset))
}
