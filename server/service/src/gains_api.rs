//! `GET`/`PUT /gains` and `POST /gains/save`: what an operator tunes live — the AIPID
//! supervisor (on/off, γ, the initial gains of each leg, the clamps), the paper
//! predictor's tracking differentiators (δ of each stage) and the drives' executive
//! filters (Table I). A change is validated as a whole, then applied at one tick
//! boundary of the loop, and kept for the next observations; it reaches the profile
//! file only by an explicit save.

use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use serde::Serialize;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::events::{CommandResult, EventBody};
use super::gain_settings::{GainsBody, GainsSettings, gain_keys};
use super::{ApiError, AppState};
use feedtrack_rt::{GainSet, Refusal, RequestError};

/// `GET /gains`: the settings in force and, while tracking, the adapted gains.
#[derive(Debug, Serialize)]
pub struct GainsState {
    /// The settings in force.
    #[serde(flatten)]
    pub settings: GainsSettings,
    /// The adapted gains of legs 1–6 now, while an observation runs.
    pub current: Option<Vec<GainsBody>>,
}

/// The settings' schema with `current` beside them. A derived schema would be
/// `allOf` the settings, which refuse other properties, and `current`: no body is both.
impl utoipa::PartialSchema for GainsState {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::RefOr;
        use utoipa::openapi::schema::{ArrayBuilder, Schema, SchemaType, Type};
        let RefOr::T(Schema::Object(mut object)) =
            <GainsSettings as utoipa::PartialSchema>::schema()
        else {
            unreachable!("the settings are a derived object schema")
        };
        object.description =
            Some("The settings in force and, while tracking, the adapted gains.".into());
        let current = ArrayBuilder::new()
            .schema_type(SchemaType::from_iter([Type::Array, Type::Null]))
            .items(GainsBody::schema())
            .min_items(Some(6))
            .max_items(Some(6))
            .description(Some(
                "The adapted gains of legs 1–6 now, while an observation runs; null otherwise.",
            ));
        object.properties.insert("current".into(), current.into());
        object.required.push("current".into());
        RefOr::T(Schema::Object(object))
    }
}

impl ToSchema for GainsState {
    fn schemas(
        schemas: &mut Vec<(
            String,
            utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>,
        )>,
    ) {
        <GainsSettings as ToSchema>::schemas(schemas);
    }
}

/// `POST /gains/save`.
#[derive(Debug, Serialize, ToSchema)]
pub struct Saved {
    /// The profile file written.
    pub profile_file: String,
}

fn state_of(gains: &GainSet, state: &AppState) -> GainsState {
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
        settings: GainsSettings::of(gains),
        current,
    }
}

/// The settings in force and, while tracking, the six legs' adapted gains.
#[utoipa::path(get, path = "/gains", tag = "control", responses((status = OK, description = "The settings in force and the legs' adapted gains", body = GainsState)))]
async fn get_gains(State(state): State<AppState>) -> Json<GainsState> {
    let gains = *state.gains.lock().expect("no panic holds the lock");
    Json(state_of(&gains, &state))
}

/// Changes every tuned value at one tick boundary of the loop: the drives' executive
/// filters at once in any mode; while an observation runs, its supervisor and
/// differentiators too — the adapted gains and integrators are kept (clamped into the
/// new limits), the new initial gains are what the leakage pulls towards. The next
/// observations start from these settings. A refused request changes nothing.
#[utoipa::path(put, path = "/gains", tag = "control", request_body = GainsSettings,
    responses((status = OK, description = "Applied at a tick boundary; the settings now in force", body = GainsState),
        (status = 400, description = "malformed JSON (NaN included), an unknown or missing field, not six legs"),
        (status = 409, description = "the loop is shutting down"),
        (status = 422, description = "a value out of range, with the field: negative, not positive, min above max, initial outside the clamps")))]
async fn put_gains(
    State(state): State<AppState>,
    body: Result<Json<GainsSettings>, JsonRejection>,
) -> Result<Json<GainsState>, ApiError> {
    let Json(req) = body.map_err(ApiError::from)?;
    // One change at a time, so what the pump records as old and new is the order applied.
    let _one = state.gains_change.lock().await;
    let current = *state.gains.lock().expect("no panic holds the lock");
    let gains = req
        .apply(&current)
        .map_err(|e| ApiError::Unprocessable(format!("gains: {e}")))?;
    // The pump alone writes the gains in force, in the loop's order, so a rollback
    // (`rt::guard`) and this change land as the loop made them; the answer waits until
    // the pump has seen this change, so a read after it sees it (or a later rollback).
    let mut applied = state.pumped.gains_changes.subscribe();
    let before = *applied.borrow_and_update();
    let rt = state.rt.clone();
    let sent = tokio::task::spawn_blocking(move || rt.set_gains(gains)).await;
    if matches!(sent, Ok(Ok(()))) {
        let seen = applied.wait_for(|n| *n > before);
        if tokio::time::timeout(std::time::Duration::from_secs(2), seen)
            .await
            .is_err()
        {
            tracing::warn!("the loop took a gain change the pump has not reported within 2 s");
        }
    }
    sent.map_err(|e| ApiError::Internal(e.into()))?
        .map_err(|e| match e {
            RequestError::Refused(Refusal::InvalidGains(e)) => {
                ApiError::Unprocessable(format!("gains: {e}"))
            }
            RequestError::Refused(r) => ApiError::Conflict(r.to_string()),
            other => super::control_api::loop_unavailable(other),
        })?;
    Ok(Json(state_of(&gains, &state)))
}

/// Writes the settings in force into the profile file the service was started with
/// (`serve --profile FILE`): only the keys these settings own change — the
/// supervisor's `enabled`, `gamma_per_s`, `initial`, `min`, `max`, the predictor's
/// `length_delta_m_s2` and `rate_delta_m_s3`, the simulated drives'
/// `sim.actuators.kp`, `ki`, `kd` — with the file's comments and layout kept. The result
/// is checked with the profile loader before it replaces the file (atomically).
#[utoipa::path(post, path = "/gains/save", tag = "control",
    responses((status = OK, description = "Written into the profile file", body = Saved),
        (status = 409, description = "no profile file to write (the built-in profile), or it cannot be written")))]
async fn save_gains(State(state): State<AppState>) -> Result<Json<Saved>, ApiError> {
    let gains = *state.gains.lock().expect("no panic holds the lock");
    let path = state.profile.source.clone();
    let result = match path.clone() {
        None => Err(ApiError::Conflict(
            "the service runs on the built-in profile, which is no file to save to: \
             start it with --profile FILE"
                .into(),
        )),
        Some(path) => {
            let edit = gain_keys(&gains);
            tokio::task::spawn_blocking(move || feedtrack_profile::save_gains(&path, &edit))
                .await
                .map_err(|e| ApiError::Internal(e.into()))?
                .map_err(|e| match e {
                    feedtrack_profile::SaveError::File(m) => ApiError::Conflict(m),
                    feedtrack_profile::SaveError::Invalid(m) => {
                        ApiError::Internal(anyhow::anyhow!("the saved profile would not load: {m}"))
                    }
                })
        }
    };
    if let Some(run) = state.rt.status().run_id {
        let reason = match &result {
            Ok(()) => None,
            Err(ApiError::Conflict(m)) => Some(m.clone()),
            Err(_) => Some("failed".to_string()),
        };
        let body = EventBody::Command {
            tick: None,
            command: "save_gains",
            result: if reason.is_none() {
                CommandResult::Accepted
            } else {
                CommandResult::Refused
            },
            reason,
            profile_file: path.as_ref().map(|p| p.display().to_string()),
            gains: Some(GainsSettings::of(&gains)),
        };
        let _ = state
            .recorder
            .append_event(run as i64, body.stored(None))
            .await;
    }
    result?;
    Ok(Json(Saved {
        profile_file: path.map(|p| p.display().to_string()).unwrap_or_default(),
    }))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(get_gains, put_gains))
        .routes(routes!(save_gains))
}
