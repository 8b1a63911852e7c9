//! `GET`/`PUT /gains` and `POST /gains/save`: what an operator tunes live — the AIPID
//! supervisor (on/off, γ, the initial gains of each leg, the clamps), the paper
//! predictor's tracking differentiators (δ of each stage) and the drives' executive
//! filters (Table I). A change is validated as a whole, then applied at one tick
//! boundary of the loop, and kept for the next observations; it reaches the profile
//! file only by an explicit save.

use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use feedtrack_control::aipid::Gains;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::events::{CommandResult, EventBody};
use super::{ApiError, AppState};
use feedtrack_recorder::NewEvent;
use feedtrack_rt::{GainSet, Refusal, RequestError};

/// One set of AIPID gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GainsBody {
    /// Proportional gain (dimensionless: m of correction per m of error).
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

/// One drive's executive PID filter, in the motion controller's units (paper Table I;
/// `server/control/src/executive.rs` gives the scaling to SI). The velocity and
/// acceleration feed-forward are not tuned here: they stay matched to the leg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ExecutiveBody {
    /// Proportional gain: DAC counts per encoder count of error (before the output
    /// gain). Positive.
    pub kp: f64,
    /// Integral gain: DAC counts per 2^8 counts·samples of summed error. Not negative.
    pub ki: f64,
    /// Derivative gain: DAC counts per count of error change over one 0.5 ms sample.
    /// Not negative.
    pub kd: f64,
}

/// The speed factors δ of the paper predictor's two serial tracking differentiators
/// (Eqs. 5–8); their steps and filter factors stay the profile's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DifferentiatorBody {
    /// δ of the first stage (virtual leg length), m/s². Positive.
    pub length_delta_m_s2: f64,
    /// δ of the second stage (virtual leg velocity), m/s³. Positive.
    pub rate_delta_m_s3: f64,
}

/// Every tuned value: the body of `PUT /gains`, and of `GET /gains` beside `current`.
/// A `PUT` gives every field (strict: an unknown field is refused).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GainsSettings {
    /// Whether the AIPID supervisor revises the plan.
    pub enabled: bool,
    /// Adaptation rate γ of Eq. 22, 1/s (0: fixed gains). Not negative.
    pub gamma_per_s: f64,
    /// The supervisor's initial gains of legs 1–6 (exactly six), each within
    /// [`min`, `max`]: where a run starts and what the leakage pulls each leg towards.
    #[schema(min_items = 6, max_items = 6)]
    pub initial: [GainsBody; 6],
    /// Lower clamps of the adapted gains (every leg).
    pub min: GainsBody,
    /// Upper clamps of the adapted gains (every leg).
    pub max: GainsBody,
    /// The six drives' executive filters, legs 1–6 (exactly six).
    #[schema(min_items = 6, max_items = 6)]
    pub executive: [ExecutiveBody; 6],
    /// The tracking differentiators' speed factors.
    pub differentiator: DifferentiatorBody,
}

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

impl GainsSettings {
    /// The settings of a gain set.
    pub fn of(g: &GainSet) -> Self {
        let s = &g.supervisor;
        GainsSettings {
            enabled: s.enabled,
            gamma_per_s: s.gamma,
            initial: s.initial.map(GainsBody::from),
            min: s.min.into(),
            max: s.max.into(),
            executive: g.executive.map(|e| ExecutiveBody {
                kp: e.kp,
                ki: e.ki,
                kd: e.kd,
            }),
            differentiator: DifferentiatorBody {
                length_delta_m_s2: g.length_td.delta(),
                rate_delta_m_s3: g.rate_td.delta(),
            },
        }
    }

    /// The profile keys these settings are saved as.
    fn keys(&self) -> feedtrack_profile::GainKeys {
        let section = |b: GainsBody| feedtrack_profile::GainsSection {
            kp: b.kp,
            ki_per_s: b.ki_per_s,
            kd_s: b.kd_s,
        };
        feedtrack_profile::GainKeys {
            enabled: self.enabled,
            gamma_per_s: self.gamma_per_s,
            initial: self.initial.map(section),
            min: section(self.min),
            max: section(self.max),
            length_delta_m_s2: self.differentiator.length_delta_m_s2,
            rate_delta_m_s3: self.differentiator.rate_delta_m_s3,
            executive: self.executive.map(|e| [e.kp, e.ki, e.kd]),
        }
    }

    /// Every problem by the profile's own rules for these keys, each named by its field
    /// here and its key in the profile, in one message; `None` when there is none.
    fn problems(&self) -> Option<String> {
        let p: Vec<String> = self
            .keys()
            .problems()
            .into_iter()
            .map(|x| {
                format!(
                    "{} ({} in the profile): {}",
                    field_of(&x.path),
                    x.path,
                    x.message
                )
            })
            .collect();
        (!p.is_empty()).then(|| p.join("; "))
    }

    /// These settings on top of `base` (which gives what is not tuned here: ε, T, the
    /// leakage, the differentiators' steps, the feed-forward), validated.
    pub fn apply(&self, base: &GainSet) -> Result<GainSet, String> {
        if let Some(p) = self.problems() {
            return Err(p);
        }
        let mut g = *base;
        g.supervisor.enabled = self.enabled;
        g.supervisor.gamma = self.gamma_per_s;
        g.supervisor.initial = self.initial.map(Gains::from);
        g.supervisor.min = self.min.into();
        g.supervisor.max = self.max.into();
        for (e, body) in g.executive.iter_mut().zip(&self.executive) {
            e.kp = body.kp;
            e.ki = body.ki;
            e.kd = body.kd;
        }
        let d = &self.differentiator;
        g.length_td = base
            .length_td
            .with_delta(d.length_delta_m_s2)
            .map_err(|e| format!("differentiator.length_delta_m_s2: {e}"))?;
        g.rate_td = base
            .rate_td
            .with_delta(d.rate_delta_m_s3)
            .map_err(|e| format!("differentiator.rate_delta_m_s3: {e}"))?;
        g.validate().map_err(|e| e.to_string())?;
        Ok(g)
    }
}

/// The profile keys of a gain set.
pub(super) fn gain_keys(g: &GainSet) -> feedtrack_profile::GainKeys {
    GainsSettings::of(g).keys()
}

/// The field of [`GainsSettings`] that a profile key of [`feedtrack_profile::GainKeys`]
/// is: `supervisor.initial[2].kp` is `initial[2].kp`, `predictor.rate_delta_m_s3` is
/// `differentiator.rate_delta_m_s3`, `sim.actuators.kd[4]` is `executive[4].kd`.
fn field_of(key: &str) -> String {
    if let Some(rest) = key.strip_prefix("supervisor.") {
        return rest.to_string();
    }
    if let Some(rest) = key.strip_prefix("predictor.") {
        return format!("differentiator.{rest}");
    }
    if let Some((gain, leg)) = key
        .strip_prefix("sim.actuators.")
        .and_then(|rest| rest.split_once('['))
    {
        return format!("executive[{leg}.{gain}");
    }
    key.to_string()
}

/// The JSON of a gain set, as `PUT /gains` takes it (for events and the stream).
pub fn gains_json(g: &GainSet) -> serde_json::Value {
    serde_json::to_value(GainsSettings::of(g)).unwrap_or_default()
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
#[utoipa::path(get, path = "/gains", tag = "control", responses((status = OK, body = GainsState)))]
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
    responses((status = OK, body = GainsState),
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
            other => ApiError::Internal(anyhow::anyhow!("{other}")),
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
    responses((status = OK, body = Saved),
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
        };
        let _ = state
            .recorder
            .append_event(
                run as i64,
                NewEvent {
                    t_s: None,
                    kind: body.kind().into(),
                    severity: body.severity(),
                    message: body.message(),
                    details: body.json(),
                },
            )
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_gain_key_is_named_as_its_field() {
        for (key, field) in [
            ("supervisor.gamma_per_s", "gamma_per_s"),
            ("supervisor.initial[2].kp", "initial[2].kp"),
            ("supervisor.min.kd_s", "min.kd_s"),
            (
                "predictor.rate_delta_m_s3",
                "differentiator.rate_delta_m_s3",
            ),
            ("sim.actuators.kd[4]", "executive[4].kd"),
        ] {
            assert_eq!(field_of(key), field);
        }
    }
}
