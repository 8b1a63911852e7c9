//! The schedule's rows in the run database (`migrations/0003_schedule.sql`): entries
//! and the pause. Each change is one statement or one transaction, so a restart finds
//! the schedule as it last was.

use serde::Serialize;
use sqlx::sqlite::SqlitePool;
use sqlx::{FromRow, Row as _};
use utoipa::ToSchema;

use feedtrack_recorder::store::now_ms;

/// The state of an entry waiting for its time (the others: `started`, its run telling
/// how it went, and `skipped`, for its `reason`).
pub const QUEUED: &str = "queued";

/// One entry as stored.
#[derive(Debug, Clone, FromRow)]
pub struct EntryRow {
    pub id: i64,
    pub start_utc: String,
    pub start_ms: i64,
    pub end_ms: i64,
    pub observation: String,
    pub state: String,
    pub run_id: Option<i64>,
    pub reason: String,
    pub created_by: Option<String>,
    pub updated_at_ms: i64,
    /// The outcome of its run, when it has one (from `runs`).
    pub run_outcome: Option<String>,
}

/// An entry to store.
#[derive(Debug, Clone)]
pub struct NewEntry {
    pub start_utc: String,
    pub start_ms: i64,
    pub end_ms: i64,
    pub observation: serde_json::Value,
    pub created_by: Option<String>,
}

/// The pause.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct Pause {
    /// Whether the schedule is paused: no entry begins.
    pub paused: bool,
    /// Why; `null` when it runs.
    #[schema(required = true)]
    pub reason: Option<String>,
}

const COLUMNS: &str = "SELECT e.id, e.start_utc, e.start_ms, e.end_ms, e.observation, e.state, \
     e.run_id, e.reason, e.created_by, e.updated_at_ms, r.outcome AS run_outcome \
     FROM schedule_entries e LEFT JOIN runs r ON r.id = e.run_id";

/// The entries, by start: every queued one, and the `history` latest of the others.
pub async fn list(pool: &SqlitePool, history: i64) -> Result<Vec<EntryRow>, sqlx::Error> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "{COLUMNS} WHERE e.state = 'queued' OR e.id IN \
         (SELECT id FROM schedule_entries WHERE state != 'queued' ORDER BY start_ms DESC, id DESC LIMIT ?) \
         ORDER BY e.start_ms, e.id"
    )))
    .bind(history)
    .fetch_all(pool)
    .await
}

/// One entry.
pub async fn get(pool: &SqlitePool, id: i64) -> Result<Option<EntryRow>, sqlx::Error> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!("{COLUMNS} WHERE e.id = ?")))
        .bind(id)
        .fetch_optional(pool)
        .await
}

/// The queued entry that starts first.
pub async fn next_queued(pool: &SqlitePool) -> Result<Option<EntryRow>, sqlx::Error> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "{COLUMNS} WHERE e.state = 'queued' ORDER BY e.start_ms, e.id LIMIT 1"
    )))
    .fetch_optional(pool)
    .await
}

/// The first queued entry other than `except` whose span overlaps `[start_ms, end_ms)`.
pub async fn overlapping(
    pool: &SqlitePool,
    start_ms: i64,
    end_ms: i64,
    except: Option<i64>,
) -> Result<Option<EntryRow>, sqlx::Error> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "{COLUMNS} WHERE e.state = 'queued' AND e.start_ms < ? AND ? < e.end_ms AND e.id != ? \
         ORDER BY e.start_ms LIMIT 1"
    )))
    .bind(end_ms)
    .bind(start_ms)
    .bind(except.unwrap_or(-1))
    .fetch_optional(pool)
    .await
}

/// Stores a new queued entry; its id.
pub async fn insert(pool: &SqlitePool, entry: &NewEntry) -> Result<i64, sqlx::Error> {
    let now = now_ms();
    let r = sqlx::query(
        "INSERT INTO schedule_entries (start_utc, start_ms, end_ms, observation, created_by, \
         created_at_ms, updated_at_ms) VALUES (?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(&entry.start_utc)
    .bind(entry.start_ms)
    .bind(entry.end_ms)
    .bind(entry.observation.to_string())
    .bind(&entry.created_by)
    .bind(now)
    .bind(now)
    .execute(pool)
    .await?;
    Ok(r.last_insert_rowid())
}

/// Replaces queued entry `id`; false when it is not (or no longer) queued.
pub async fn replace(pool: &SqlitePool, id: i64, entry: &NewEntry) -> Result<bool, sqlx::Error> {
    let r = sqlx::query(
        "UPDATE schedule_entries SET start_utc = ?, start_ms = ?, end_ms = ?, observation = ?, \
         created_by = ?, updated_at_ms = ? WHERE id = ? AND state = 'queued'",
    )
    .bind(&entry.start_utc)
    .bind(entry.start_ms)
    .bind(entry.end_ms)
    .bind(entry.observation.to_string())
    .bind(&entry.created_by)
    .bind(now_ms())
    .bind(id)
    .execute(pool)
    .await?;
    Ok(r.rows_affected() == 1)
}

/// Removes queued entry `id`; false when it is not (or no longer) queued.
pub async fn delete_queued(pool: &SqlitePool, id: i64) -> Result<bool, sqlx::Error> {
    let r = sqlx::query("DELETE FROM schedule_entries WHERE id = ? AND state = 'queued'")
        .bind(id)
        .execute(pool)
        .await?;
    Ok(r.rows_affected() == 1)
}

/// Marks queued entry `id` started as run `run_id`.
pub async fn mark_started(pool: &SqlitePool, id: i64, run_id: u64) -> Result<(), sqlx::Error> {
    sqlx::query(
        "UPDATE schedule_entries SET state = 'started', run_id = ?, updated_at_ms = ? \
         WHERE id = ? AND state = 'queued'",
    )
    .bind(run_id as i64)
    .bind(now_ms())
    .bind(id)
    .execute(pool)
    .await?;
    Ok(())
}

/// Marks queued entry `id` skipped, for `reason`.
pub async fn mark_skipped(pool: &SqlitePool, id: i64, reason: &str) -> Result<(), sqlx::Error> {
    sqlx::query(
        "UPDATE schedule_entries SET state = 'skipped', reason = ?, updated_at_ms = ? \
         WHERE id = ? AND state = 'queued'",
    )
    .bind(reason)
    .bind(now_ms())
    .bind(id)
    .execute(pool)
    .await?;
    Ok(())
}

/// The pause as stored.
pub async fn pause(pool: &SqlitePool) -> Result<Pause, sqlx::Error> {
    let row = sqlx::query("SELECT paused, reason FROM schedule_state WHERE id = 1")
        .fetch_one(pool)
        .await?;
    let paused = row.get::<i64, _>(0) != 0;
    Ok(Pause {
        paused,
        reason: paused.then(|| row.get::<String, _>(1)),
    })
}

/// Pauses (with `reason`) or resumes (`None`) the schedule.
pub async fn set_pause(pool: &SqlitePool, reason: Option<&str>) -> Result<(), sqlx::Error> {
    sqlx::query("UPDATE schedule_state SET paused = ?, reason = ?, changed_at_ms = ? WHERE id = 1")
        .bind(i64::from(reason.is_some()))
        .bind(reason.unwrap_or(""))
        .bind(now_ms())
        .execute(pool)
        .await?;
    Ok(())
}
