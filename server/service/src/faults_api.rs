//! Fault injection into the simulated devices: `POST /faults` (one fault, now or at a
//! track time of the current run), `GET /faults` (active and scheduled), `DELETE
//! /faults` (clear all). Each request reaches the loop as one command through its
//! queue and is applied at a tick boundary; hardware refuses them with a 409.

use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use axum::http::StatusCode;
use feedtrack_plant::faults::{EncoderFailure, FaultError, FaultKind, InjectedFault};
use serde::Serialize;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{ApiError, AppState};
use feedtrack_profile::FaultSpec;
use feedtrack_rt::commands::{FaultRequest, FaultStart};
use feedtrack_rt::{Command, Refusal, RequestError};

/// One injected fault as `GET /faults` lists it.
#[derive(Debug, Serialize, ToSchema)]
pub struct FaultEntry {
    /// "active" or "scheduled".
    pub state: &'static str,
    /// When it starts and ends, s on the loop's clock (`now_s`'s).
    pub start_loop_s: f64,
    /// When it ends, s (loop clock).
    pub end_loop_s: f64,
    /// The fault as `POST /faults` takes it (`start_s` left out).
    #[serde(flatten)]
    pub fault: FaultSpec,
}

/// `GET /faults`.
#[derive(Debug, Serialize, ToSchema)]
pub struct FaultsBody {
    /// The loop's clock now, s.
    pub now_s: f64,
    /// Active faults, then scheduled ones, each by start time.
    pub faults: Vec<FaultEntry>,
}

/// The request form of a fault in the table.
fn spec_of(f: &InjectedFault) -> FaultSpec {
    let mut spec = FaultSpec {
        kind: f.kind.name().to_string(),
        start_s: None,
        duration_s: f.duration_s,
        sigma_mm: None,
        sigma_mrad: None,
        leg: None,
        reading: None,
        winch: None,
        speed_m_s: None,
        force_n: None,
        rise_s: None,
    };
    match f.kind {
        FaultKind::TrackerDropout => {}
        FaultKind::TrackerNoise { sigma_m, sigma_rad } => {
            spec.sigma_mm = Some(sigma_m * 1e3);
            spec.sigma_mrad = Some(sigma_rad * 1e3);
        }
        FaultKind::ActuatorStall { leg } => spec.leg = Some(leg as u32 + 1),
        FaultKind::EncoderLoss { leg, reading } => {
            spec.leg = Some(leg as u32 + 1);
            spec.reading = Some(
                match reading {
                    EncoderFailure::NotANumber => "nan",
                    EncoderFailure::Frozen => "frozen",
                }
                .to_string(),
            );
        }
        FaultKind::WinchSlip {
            winch,
            speed_m_per_s,
        } => {
            spec.winch = Some(winch as u32 + 1);
            spec.speed_m_s = Some(speed_m_per_s);
        }
        FaultKind::WinchStop { winch } => spec.winch = Some(winch as u32 + 1),
        FaultKind::Gust { force_n, rise_s } => {
            spec.force_n = Some([force_n.x, force_n.y, force_n.z]);
            spec.rise_s = Some(rise_s);
        }
    }
    spec
}

fn listing(state: &AppState) -> FaultsBody {
    let now_s = state.rt.counters().ticks as f64 * state.rt.controller_config().period_s;
    let table = state.sim_faults.table();
    let mut faults: Vec<FaultEntry> = table
        .iter()
        .filter(|f| f.end_s() > now_s)
        .map(|f| FaultEntry {
            state: if f.active_at(now_s) {
                "active"
            } else {
                "scheduled"
            },
            start_loop_s: f.start_s,
            end_loop_s: f.end_s(),
            fault: spec_of(f),
        })
        .collect();
    faults.sort_by(|a, b| {
        (a.state != "active")
            .cmp(&(b.state != "active"))
            .then(a.start_loop_s.total_cmp(&b.start_loop_s))
    });
    FaultsBody { now_s, faults }
}

fn refused(e: RequestError) -> ApiError {
    match e {
        RequestError::Refused(Refusal::Fault(FaultError::InvalidParameter(m))) => {
            ApiError::Unprocessable(m.to_string())
        }
        RequestError::Refused(
            r @ (Refusal::NotSimulated | Refusal::NoRunClock | Refusal::Fault(_)),
        ) => ApiError::Conflict(r.to_string()),
        RequestError::Refused(r) => ApiError::Unprocessable(r.to_string()),
        other => super::control_api::loop_unavailable(other),
    }
}

async fn send(state: &AppState, command: Command) -> Result<(), ApiError> {
    if !state.profile.drivers.any_sim() {
        return Err(ApiError::Conflict(Refusal::NotSimulated.to_string()));
    }
    let rt = state.rt.clone();
    tokio::task::spawn_blocking(move || rt.request(command))
        .await
        .map_err(|e| ApiError::Internal(e.into()))?
        .map_err(refused)
}

/// The injected faults that are active or still to come.
#[utoipa::path(get, path = "/faults", tag = "faults",
    responses((status = OK, description = "The injected faults, active and pending", body = FaultsBody)))]
async fn list_faults(State(state): State<AppState>) -> Json<FaultsBody> {
    Json(listing(&state))
}

/// Injects one fault into the simulated devices: now, or at `start_s` of the current
/// run's track time. Nothing changes on a refusal.
#[utoipa::path(post, path = "/faults", tag = "faults", request_body = FaultSpec,
    responses((status = CREATED, description = "Injected; the table as the loop publishes it", body = FaultsBody),
        (status = 400, description = "malformed JSON or an unknown field"),
        (status = 422, description = "a parameter missing, of another kind or out of range (named)"),
        (status = 409, description = "hardware not simulated, the fault table full, or a track time without a run")))]
async fn inject_fault(
    State(state): State<AppState>,
    body: Result<Json<FaultSpec>, JsonRejection>,
) -> Result<(StatusCode, Json<FaultsBody>), ApiError> {
    let Json(spec) = body?;
    let kind = spec
        .fault_kind()
        .map_err(|e| ApiError::Unprocessable(e.to_string()))?;
    let start = spec.start_s.map_or(FaultStart::Now, FaultStart::TrackTime);
    send(
        &state,
        Command::InjectFault(FaultRequest {
            kind,
            start,
            duration_s: spec.duration_s,
        }),
    )
    .await?;
    tracing::info!(kind = spec.kind, "fault injected");
    Ok((StatusCode::CREATED, Json(listing(&state))))
}

/// Removes every injected fault; the devices behave again from the next tick.
#[utoipa::path(delete, path = "/faults", tag = "faults",
    responses((status = OK, description = "Every injected fault removed; the table as the loop publishes it", body = FaultsBody), (status = 409, description = "hardware not simulated")))]
async fn clear_faults(State(state): State<AppState>) -> Result<Json<FaultsBody>, ApiError> {
    send(&state, Command::ClearFaults).await?;
    Ok(Json(listing(&state)))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(list_faults, inject_fault, clear_faults))
}
