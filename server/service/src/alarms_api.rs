//! `GET /alarms`, `POST /alarms/{id}/ack`, `POST /alarms/{id}/shelve`,
//! `POST /alarms/{id}/unshelve`: the server's alarm list and what an operator does with
//! it. Every change reaches the stream as an `alarm` event, and the run's event log
//! while a run is on. A refused request changes nothing.

use std::time::Duration;

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::{Extension, Json};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::alarm_list::{AlarmView, ListError, MAX_SHELVE_S};
use super::auth::Principal;
use super::events::EventBody;
use super::{ApiError, AppState};

/// `GET /alarms`.
#[derive(Debug, Serialize, ToSchema)]
pub struct AlarmsBody {
    /// ok, warning, alarm or fault: the highest severity active and not shelved.
    pub state: &'static str,
    /// Every alarm not normal (active, unacknowledged or shelved), most severe first.
    pub alarms: Vec<AlarmView>,
}

/// `POST /alarms/{id}/shelve`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ShelveBody {
    /// How long, s: more than 0, at most 28800 (8 h).
    pub duration_s: f64,
}

/// The list and the overall state.
#[utoipa::path(get, path = "/alarms", tag = "alarms", responses((status = OK, description = "The overall state and every listed alarm", body = AlarmsBody)))]
async fn list(State(state): State<AppState>) -> Json<AlarmsBody> {
    let alarms = state.pumped.alarms();
    Json(AlarmsBody {
        state: alarms.overall().name(),
        alarms: alarms.listed(),
    })
}

fn refused(e: ListError) -> ApiError {
    match e {
        ListError::Unknown(_) => ApiError::NotFound(e.to_string()),
        _ => ApiError::Conflict(e.to_string()),
    }
}

/// Applies `f` to the list, publishes the change and logs it in the run's event log.
async fn change(
    state: &AppState,
    what: &'static str,
    by: Option<&str>,
    f: impl FnOnce(&mut super::alarm_list::AlarmList) -> Result<AlarmView, ListError>,
) -> Result<Json<AlarmView>, ApiError> {
    let view = {
        let mut alarms = state.pumped.alarms();
        let view = f(&mut alarms).map_err(refused)?;
        super::pump::publish_alarm_changes(&mut alarms, &state.stream);
        view
    };
    if let Some(run) = state.rt.status().run_id {
        let body = EventBody::AlarmHandled {
            tick: state.rt.counters().ticks,
            state: what,
            alarm: view.id,
            by: by.map(str::to_string),
            shelved_until: view.shelved_until,
            acked_by: view.acked_by.clone(),
        };
        let event = body.stored(None);
        if let Err(e) = state.recorder.append_event(run as i64, event).await {
            tracing::warn!(run, "an alarm's {what} was not logged: {e}");
        }
    }
    Ok(Json(view))
}

/// Acknowledges an alarm; one that has returned to normal leaves the list.
#[utoipa::path(post, path = "/alarms/{id}/ack", tag = "alarms",
    params(("id" = String, Path, description = "the alarm's id (docs/ALARMS.md)")),
    responses((status = OK, description = "Acknowledged; the alarm as it now is", body = AlarmView), (status = 404, description = "no such alarm"),
        (status = 409, description = "nothing to acknowledge")))]
async fn ack(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
    Path(id): Path<String>,
) -> Result<Json<AlarmView>, ApiError> {
    let by = who.map(|Extension(p)| p.name);
    change(&state, "acknowledged", by.as_deref(), |l| {
        l.ack(&id, by.clone())
    })
    .await
}

/// Shelves an alarm for `duration_s`: out of the overall state until then, when it
/// comes back as its condition is. A fault cannot be shelved.
#[utoipa::path(post, path = "/alarms/{id}/shelve", tag = "alarms", request_body = ShelveBody,
    params(("id" = String, Path, description = "the alarm's id (docs/ALARMS.md)")),
    responses((status = OK, description = "Shelved; the alarm as it now is", body = AlarmView), (status = 400, description = "malformed JSON or unknown field"),
        (status = 404, description = "no such alarm"), (status = 409, description = "a fault"),
        (status = 422, description = "a duration out of (0, 28800] s")))]
async fn shelve(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
    Path(id): Path<String>,
    body: Result<Json<ShelveBody>, JsonRejection>,
) -> Result<Json<AlarmView>, ApiError> {
    let Json(body) = body.map_err(ApiError::from)?;
    let d = body.duration_s;
    if !(d.is_finite() && d > 0.0 && d <= MAX_SHELVE_S) {
        return Err(ApiError::Unprocessable(format!(
            "duration_s: must be more than 0 and at most {MAX_SHELVE_S} (8 h), is {d}"
        )));
    }
    let by = who.map(|Extension(p)| p.name);
    change(&state, "shelved", by.as_deref(), |l| {
        l.shelve(&id, Duration::from_secs_f64(d))
    })
    .await
}

/// Ends an alarm's shelving now.
#[utoipa::path(post, path = "/alarms/{id}/unshelve", tag = "alarms",
    params(("id" = String, Path, description = "the alarm's id (docs/ALARMS.md)")),
    responses((status = OK, description = "Unshelved; the alarm as it now is", body = AlarmView), (status = 404, description = "no such alarm"),
        (status = 409, description = "not shelved")))]
async fn unshelve(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
    Path(id): Path<String>,
) -> Result<Json<AlarmView>, ApiError> {
    let by = who.map(|Extension(p)| p.name);
    change(&state, "unshelved", by.as_deref(), |l| l.unshelve(&id)).await
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list))
        .routes(routes!(ack))
        .routes(routes!(shelve))
        .routes(routes!(unshelve))
}
