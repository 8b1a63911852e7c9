//! The observing schedule: observations queued with their start times in the run
//! database, begun by the console when due, one at a time, each a normal run.
//!
//! `GET /schedule` lists it; `POST /schedule`, `PUT /schedule/{id}` and `DELETE
//! /schedule/{id}` edit its queued entries (operator with the lease, by the default
//! rule); `POST /schedule/pause` and `POST /schedule/resume` hold and release it. An
//! entry is checked as a start is (the whole observation preflighted at its time) and
//! may not overlap another queued one. [`runner`] begins entries when due ([`plan`]
//! decides), skips what cannot be observed with the reason, and pauses the schedule on
//! an E-stop or a fault until an operator resumes it.

pub mod plan;
pub mod runner;
pub mod table;

use axum::Json;
use axum::extract::rejection::JsonRejection;
use axum::extract::{Extension, Path, State};
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use tokio::sync::{Mutex, Notify};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::auth::Principal;
use super::control_api::{self, ObservingMode, StartObservation};
use super::events::EventBody;
use super::{ApiError, AppState};
use feedtrack_sky::UtcInstant;

/// How many entries that are no longer queued `GET /schedule` shows, the latest.
const HISTORY: i64 = 200;

/// The longest a schedule entry may lie ahead, s: as for a start's `start_utc`.
const MAX_AHEAD_S: f64 = 86_400.0;

/// What the schedule's handlers and its runner share.
#[derive(Debug, Default)]
pub struct Schedule {
    /// Held by an edit and by a pass of the runner: an entry cannot change under the
    /// runner's feet between its check and its start.
    changes: Mutex<()>,
    /// Wakes the runner at once after an edit or a resume.
    wake: Notify,
    /// Set when the service shuts down: the runner begins nothing more and ends.
    stopping: std::sync::atomic::AtomicBool,
}

impl Schedule {
    /// Tells the runner to end after its current pass (none begins an entry after).
    pub fn stop(&self) {
        self.stopping
            .store(true, std::sync::atomic::Ordering::SeqCst);
        self.wake.notify_one();
    }
}

/// `POST /schedule`, `PUT /schedule/{id}`: an entry.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewScheduleEntry {
    /// When, ISO 8601 UTC, at most 24 h ahead: a source's track time 0 (its approach
    /// and settling come before), or when an `hour-angle` run begins (they come after).
    pub start_utc: String,
    /// What: a `POST /observations` body without `start_utc`.
    #[schema(value_type = StartObservation)]
    pub observation: serde_json::Value,
}

/// One entry of the schedule.
#[derive(Debug, Serialize, ToSchema)]
pub struct ScheduleEntry {
    pub id: i64,
    /// When it starts, ISO 8601 UTC, as given.
    pub start_utc: String,
    /// When its observation ends at the latest, ISO 8601 UTC.
    pub end_utc: String,
    /// Its observing mode.
    pub mode: String,
    /// Its observation's label; `null`: none.
    #[schema(required = true)]
    pub label: Option<String>,
    /// queued, started (its run tells how it went) or skipped.
    pub state: String,
    /// The run it started.
    #[schema(required = true)]
    pub run_id: Option<i64>,
    /// That run's outcome: running, completed, stopped, faulted or aborted.
    #[schema(required = true)]
    pub run_outcome: Option<String>,
    /// Why it was skipped.
    #[schema(required = true)]
    pub reason: Option<String>,
    /// Who queued it (the token's name).
    #[schema(required = true)]
    pub created_by: Option<String>,
    /// The observation, as queued.
    #[schema(value_type = StartObservation)]
    pub observation: serde_json::Value,
}

/// `GET /schedule`.
#[derive(Debug, Serialize, ToSchema)]
pub struct ScheduleBody {
    /// Whether the schedule is paused: no entry begins until it is resumed.
    pub paused: bool,
    /// Why it paused.
    #[schema(required = true)]
    pub paused_reason: Option<String>,
    /// Every queued entry and the latest others, by start.
    pub entries: Vec<ScheduleEntry>,
}

/// `POST /schedule/pause`.
#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PauseRequest {
    /// Why, for the others on shift (default: "paused by NAME").
    pub reason: Option<String>,
}

fn database(e: sqlx::Error) -> ApiError {
    ApiError::Internal(anyhow::Error::new(e).context("the schedule's table"))
}

/// ISO 8601 of Unix ms `ms`.
fn iso_of_ms(ms: i64) -> String {
    UtcInstant::from_unix_s(ms as f64 / 1e3)
        .map(UtcInstant::to_iso)
        .unwrap_or_else(|_| format!("unix ms {ms}"))
}

fn view(row: table::EntryRow) -> ScheduleEntry {
    let observation: serde_json::Value =
        serde_json::from_str(&row.observation).unwrap_or(serde_json::Value::Null);
    let mode = observation["mode"]
        .as_str()
        .unwrap_or("hour-angle")
        .to_string();
    ScheduleEntry {
        id: row.id,
        end_utc: iso_of_ms(row.end_ms),
        start_utc: row.start_utc,
        mode,
        label: observation["label"].as_str().map(str::to_string),
        state: row.state,
        run_id: row.run_id,
        run_outcome: row.run_outcome,
        reason: (!row.reason.is_empty()).then_some(row.reason),
        created_by: row.created_by,
        observation,
    }
}

/// The start request of an entry: its observation with its start put in for a source.
/// An error is a sentence for the operator.
pub(super) fn request_of(
    start_utc: &str,
    observation: &serde_json::Value,
) -> Result<StartObservation, ApiError> {
    if !observation.is_object() {
        return Err(ApiError::BadRequest(
            "observation must be a POST /observations body (a JSON object)".into(),
        ));
    }
    if observation.get("start_utc").is_some() {
        return Err(ApiError::Unprocessable(
            "observation: give start_utc on the entry, not in its observation".into(),
        ));
    }
    let mut req: StartObservation = serde_json::from_value(observation.clone())
        .map_err(|e| ApiError::BadRequest(format!("observation: {e}")))?;
    if req.mode != ObservingMode::HourAngle {
        req.start_utc = Some(start_utc.to_string());
    }
    Ok(req)
}

/// `entry` checked as a start would be at its time, with the span it takes; or why not.
async fn checked(
    state: &AppState,
    entry: &NewScheduleEntry,
    replacing: Option<i64>,
    by: Option<String>,
) -> Result<table::NewEntry, ApiError> {
    let start = UtcInstant::parse_iso(&entry.start_utc).map_err(|e| {
        ApiError::Unprocessable(format!(
            "start_utc {:?} is not an ISO 8601 UTC instant (YYYY-MM-DDTHH:MM:SSZ): {e}",
            entry.start_utc
        ))
    })?;
    let req = request_of(&entry.start_utc, &entry.observation)?;
    let clock = |e: feedtrack_sky::TimeError| ApiError::Internal(anyhow::anyhow!("the clock: {e}"));
    let now = UtcInstant::now().map_err(clock)?;
    let ahead_s = start.seconds_since(now);
    // A source's start is checked by the start's own rules; an hour-angle run's here.
    if req.mode == ObservingMode::HourAngle && !(0.0..=MAX_AHEAD_S).contains(&ahead_s) {
        return Err(ApiError::Unprocessable(format!(
            "start_utc {} must lie between now ({}) and 24 h ahead",
            entry.start_utc,
            now.to_iso()
        )));
    }
    let (track, prepared) = control_api::check(state, &req).await?;
    let start_ms = (start.to_unix_s().map_err(clock)? * 1e3).round() as i64;
    let lasts_s = match req.mode {
        ObservingMode::HourAngle => state.rt.lead_s(&prepared) + track.duration_s(),
        _ => track.duration_s(),
    };
    let end_ms = start_ms + (lasts_s * 1e3).ceil() as i64;
    let pool = state.store.pool();
    if let Some(other) = table::overlapping(pool, start_ms, end_ms, replacing)
        .await
        .map_err(database)?
    {
        return Err(ApiError::Conflict(format!(
            "it would run {} – {}, overlapping entry {} ({} – {})",
            iso_of_ms(start_ms),
            iso_of_ms(end_ms),
            other.id,
            other.start_utc,
            iso_of_ms(other.end_ms)
        )));
    }
    Ok(table::NewEntry {
        start_utc: entry.start_utc.clone(),
        start_ms,
        end_ms,
        observation: entry.observation.clone(),
        created_by: by,
    })
}

fn body_of(
    body: Result<Json<NewScheduleEntry>, JsonRejection>,
) -> Result<NewScheduleEntry, ApiError> {
    body.map(|Json(b)| b).map_err(ApiError::from)
}

/// The schedule: whether it is paused, every queued entry and the latest others.
#[utoipa::path(get, path = "/schedule", tag = "schedule",
    responses((status = OK, description = "The schedule", body = ScheduleBody)))]
async fn list_schedule(State(state): State<AppState>) -> Result<Json<ScheduleBody>, ApiError> {
    let pool = state.store.pool();
    let pause = table::pause(pool).await.map_err(database)?;
    let entries = table::list(pool, HISTORY).await.map_err(database)?;
    Ok(Json(ScheduleBody {
        paused: pause.paused,
        paused_reason: pause.reason,
        entries: entries.into_iter().map(view).collect(),
    }))
}

/// Queues an observation at a start time: checked as a start is (the whole track
/// preflighted at its time), and refused when it would overlap a queued entry.
#[utoipa::path(post, path = "/schedule", tag = "schedule", request_body = NewScheduleEntry,
    responses((status = CREATED, description = "Queued", body = ScheduleEntry),
        (status = 400, description = "malformed JSON or unknown field"),
        (status = 409, description = "it overlaps a queued entry"),
        (status = 422, description = "an unreachable or malformed observation, or a start that has passed, is too soon or too far ahead")))]
async fn add_entry(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
    body: Result<Json<NewScheduleEntry>, JsonRejection>,
) -> Result<(StatusCode, Json<ScheduleEntry>), ApiError> {
    let entry = body_of(body)?;
    let by = who.map(|Extension(p)| p.name);
    let _held = state.schedule.changes.lock().await;
    let new = checked(&state, &entry, None, by).await?;
    let pool = state.store.pool();
    let id = table::insert(pool, &new).await.map_err(database)?;
    changed(&state, id, "added");
    Ok((StatusCode::CREATED, Json(stored(pool, id).await?)))
}

/// Replaces a queued entry, checked as a new one is.
#[utoipa::path(put, path = "/schedule/{id}", tag = "schedule", request_body = NewScheduleEntry,
    params(("id" = i64, Path, description = "the entry")),
    responses((status = OK, description = "Replaced", body = ScheduleEntry),
        (status = 400, description = "malformed JSON or unknown field"), (status = 404, description = "no such entry"),
        (status = 409, description = "it is no longer queued, or it overlaps another queued entry"),
        (status = 422, description = "as for POST /schedule")))]
async fn replace_entry(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
    Path(id): Path<i64>,
    body: Result<Json<NewScheduleEntry>, JsonRejection>,
) -> Result<Json<ScheduleEntry>, ApiError> {
    let entry = body_of(body)?;
    let by = who.map(|Extension(p)| p.name);
    let _held = state.schedule.changes.lock().await;
    let pool = state.store.pool();
    queued(pool, id).await?;
    let new = checked(&state, &entry, Some(id), by).await?;
    if !table::replace(pool, id, &new).await.map_err(database)? {
        return Err(ApiError::Conflict(format!(
            "entry {id} is no longer queued"
        )));
    }
    changed(&state, id, "replaced");
    Ok(Json(stored(pool, id).await?))
}

/// Entry `id` as just written, for the answer (held under the edit lock: it is there).
async fn stored(pool: &sqlx::SqlitePool, id: i64) -> Result<ScheduleEntry, ApiError> {
    let row = table::get(pool, id).await.map_err(database)?;
    row.map(view)
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("entry {id} vanished")))
}

/// Removes a queued entry (started and skipped ones stay, as the schedule's history).
#[utoipa::path(delete, path = "/schedule/{id}", tag = "schedule",
    params(("id" = i64, Path, description = "the entry")),
    responses((status = NO_CONTENT, description = "Removed"), (status = 404, description = "no such entry"),
        (status = 409, description = "it is no longer queued")))]
async fn remove_entry(
    State(state): State<AppState>,
    Path(id): Path<i64>,
) -> Result<StatusCode, ApiError> {
    let _held = state.schedule.changes.lock().await;
    let pool = state.store.pool();
    queued(pool, id).await?;
    if !table::delete_queued(pool, id).await.map_err(database)? {
        return Err(ApiError::Conflict(format!(
            "entry {id} is no longer queued"
        )));
    }
    changed(&state, id, "removed");
    Ok(StatusCode::NO_CONTENT)
}

/// Pauses the schedule: no entry begins, and one whose time passes meanwhile is skipped.
#[utoipa::path(post, path = "/schedule/pause", tag = "schedule", request_body(content = PauseRequest, description = "optional"),
    responses((status = OK, description = "Paused", body = table::Pause), (status = 400, description = "a body that is not a pause request"),
        (status = 409, description = "it is paused already")))]
async fn pause_schedule(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
    body: axum::body::Bytes,
) -> Result<Json<table::Pause>, ApiError> {
    let by = who.map(|Extension(p)| p.name);
    let body: PauseRequest = if body.is_empty() {
        PauseRequest::default()
    } else {
        serde_json::from_slice(&body)
            .map_err(|e| ApiError::BadRequest(format!("malformed pause body: {e}")))?
    };
    let reason = body
        .reason
        .filter(|r| !r.trim().is_empty())
        .unwrap_or_else(|| format!("paused by {}", by.as_deref().unwrap_or("an operator")));
    let _held = state.schedule.changes.lock().await;
    let pool = state.store.pool();
    if let Some(why) = table::pause(pool).await.map_err(database)?.reason {
        return Err(ApiError::Conflict(format!(
            "the schedule is paused already: {why}"
        )));
    }
    table::set_pause(pool, Some(&reason))
        .await
        .map_err(database)?;
    tracing::info!(reason, "schedule paused");
    state.stream.send_event(EventBody::SchedulePaused {
        reason: reason.clone(),
    });
    Ok(Json(table::Pause {
        paused: true,
        reason: Some(reason),
    }))
}

/// Resumes a paused schedule; refused while the machine is E-stopped or faulted (reset
/// it first), which would pause it again at once.
#[utoipa::path(post, path = "/schedule/resume", tag = "schedule",
    responses((status = OK, description = "Resumed", body = table::Pause),
        (status = 409, description = "it is not paused, or the machine is E-stopped or faulted")))]
async fn resume_schedule(
    State(state): State<AppState>,
    who: Option<Extension<Principal>>,
) -> Result<Json<table::Pause>, ApiError> {
    let _held = state.schedule.changes.lock().await;
    let pool = state.store.pool();
    if !table::pause(pool).await.map_err(database)?.paused {
        return Err(ApiError::Conflict("the schedule is not paused".into()));
    }
    if let runner::Halt::Yes(why) = runner::halt_of(&state.rt.status()) {
        return Err(ApiError::Conflict(format!(
            "the machine is halted ({why}): reset it before resuming the schedule"
        )));
    }
    table::set_pause(pool, None).await.map_err(database)?;
    let by = who.map(|Extension(p)| p.name);
    tracing::info!(by = by.as_deref().unwrap_or(""), "schedule resumed");
    state.stream.send_event(EventBody::ScheduleResumed { by });
    state.schedule.wake.notify_one();
    Ok(Json(table::Pause {
        paused: false,
        reason: None,
    }))
}

/// Entry `id` exists and is queued, or the error that says which it is not.
async fn queued(pool: &sqlx::SqlitePool, id: i64) -> Result<(), ApiError> {
    match table::get(pool, id).await.map_err(database)? {
        None => Err(ApiError::NotFound(format!("no schedule entry {id}"))),
        Some(row) if row.state != table::QUEUED => Err(ApiError::Conflict(format!(
            "entry {id} is {} and can no longer change",
            row.state
        ))),
        Some(_) => Ok(()),
    }
}

fn changed(state: &AppState, entry_id: i64, change: &'static str) {
    tracing::info!(entry_id, change, "schedule changed");
    state
        .stream
        .send_event(EventBody::ScheduleChanged { entry_id, change });
    state.schedule.wake.notify_one();
}

/// Marks `POST /schedule/pause`'s body optional, as the handler takes it (the path
/// macro writes every body as required).
pub(super) fn document(doc: &mut utoipa::openapi::OpenApi) {
    if let Some(item) = doc.paths.paths.get_mut("/schedule/pause")
        && let Some(post) = item.post.as_mut()
        && let Some(utoipa::openapi::RefOr::T(body)) = post.request_body.as_mut()
    {
        body.required = Some(utoipa::openapi::Required::False);
    }
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list_schedule, add_entry))
        .routes(routes!(replace_entry, remove_entry))
        .routes(routes!(pause_schedule))
        .routes(routes!(resume_schedule))
}
