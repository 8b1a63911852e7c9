//! `GET`/`PUT /gains`: the AIPID supervisor's settings. A change is validated, then
//! applied at a tick boundary of the running observation, and kept for the next ones;
//! it is written back to a profile file only by an explicit save.

use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use feedtrack_control::aipid::{AipidConfig, Gains};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{ApiError, AppState};
use crate::rt::{ModeKind, RequestError};

/// One set of PID gains.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GainsBody {
    /// Proportional gain (dimensionless).
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki_per_s: f64,
    /// Derivative gain, s.
    pub kd_s: f64,
}

impl From<Gains> for GainsBody {
    fn from(g: Gains) -> Self {
        GainsBody {
            kp: g.kp,
            ki_per_s: g.ki,
            kd_s: g.kd,
        }
    }
}

impl From<GainsBody> for Gains {
    fn from(g: GainsBody) -> Self {
        Gains {
            kp: g.kp,
            ki: g.ki_per_s,
            kd: g.kd_s,
        }
    }
}

/// `PUT /gains`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SetGains {
    /// Whether the supervisor revises the plan.
    pub enabled: bool,
    /// Adaptation rate γ of Eq. 22, 1/s.
    pub gamma_per_s: f64,
    /// Gains at the start, and what the leakage pulls towards.
    pub initial: GainsBody,
    /// Lower clamps.
    pub min: GainsBody,
    /// Upper clamps.
    pub max: GainsBody,
}

/// `GET /gains`.
#[derive(Debug, Serialize, ToSchema)]
pub struct GainsState {
    /// Whether the supervisor revises the plan.
    pub enabled: bool,
    /// Adaptation rate γ, 1/s.
    pub gamma_per_s: f64,
    /// Initial gains.
    pub initial: GainsBody,
    /// Lower clamps.
    pub min: GainsBody,
    /// Upper clamps.
    pub max: GainsBody,
    /// The adapted gains of legs 1–6 now, while an observation runs.
    pub current: Option<Vec<GainsBody>>,
}

fn state_of(config: &AipidConfig, state: &AppState) -> GainsState {
    let status = state.rt.status();
    let current = status.sample.filter(|_| status.run_id.is_some()).map(|s| {
        (0..6)
            .map(|i| GainsBody {
                kp: s.kp[i],
                ki_per_s: s.ki[i],
                kd_s: s.kd[i],
            })
            .collect()
    });
    GainsState {
        enabled: config.enabled,
        gamma_per_s: config.gamma,
        initial: config.initial.into(),
        min: config.min.into(),
        max: config.max.into(),
        current,
    }
}

/// The supervisor's settings in force and, while tracking, the adapted gains.
#[utoipa::path(get, path = "/gains", tag = "control", responses((status = OK, body = GainsState)))]
async fn get_gains(State(state): State<AppState>) -> Json<GainsState> {
    let config = *state.gains.lock().expect("no panic holds the lock");
    Json(state_of(&config, &state))
}

/// Changes the supervisor's settings: applied at the next tick of a running
/// observation, and used by the next ones.
#[utoipa::path(put, path = "/gains", tag = "control", request_body = SetGains,
    responses((status = OK, body = GainsState), (status = 400, description = "malformed JSON or unknown field"),
        (status = 422, description = "a value out of range: negative, min above max, initial outside the clamps")))]
async fn put_gains(
    State(state): State<AppState>,
    body: Result<Json<SetGains>, JsonRejection>,
) -> Result<Json<GainsState>, ApiError> {
    let Json(req) = body.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let current = *state.gains.lock().expect("no panic holds the lock");
    let config = AipidConfig {
        enabled: req.enabled,
        gamma: req.gamma_per_s,
        initial: req.initial.into(),
        min: req.min.into(),
        max: req.max.into(),
        ..current
    };
    config
        .validate()
        .map_err(|e| ApiError::Unprocessable(format!("gains: {e}")))?;
    let rt = state.rt.clone();
    let applied = tokio::task::spawn_blocking(move || {
        if rt.status().mode == ModeKind::Tracking {
            rt.set_gains(config).map(|()| true)
        } else {
            Ok(false)
        }
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))?;
    match applied {
        Ok(_) => {}
        // The run ended between the check and the command: keep them for the next one.
        Err(RequestError::Refused(crate::rt::Refusal::NotTracking { .. })) => {}
        Err(e) => return Err(ApiError::Unprocessable(e.to_string())),
    }
    *state.gains.lock().expect("no panic holds the lock") = config;
    Ok(Json(state_of(&config, &state)))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(get_gains, put_gains))
}
