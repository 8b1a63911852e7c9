//! The SQLite store of runs, telemetry chunks and events (sqlx, WAL, migrations in
//! the repository's `migrations/`).

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use sqlx::{FromRow, Row as _};
use utoipa::ToSchema;
use utoipa::openapi::{Ref, RefOr, Schema};

use super::codec::{self, CodecError, Row};

/// A run's id.
pub type RunId = i64;

/// Why the store failed. Messages are meant for an operator's alarm line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// The database file cannot be opened or prepared (missing folder, read-only file
    /// or file system, not a database).
    #[error("cannot open the run database {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// What SQLite said.
        source: sqlx::Error,
    },
    /// The schema migrations failed, typically because the file is read-only.
    #[error("cannot prepare the run database {path}: {source}")]
    Migrate {
        /// The file.
        path: PathBuf,
        /// What the migrator said.
        source: sqlx::migrate::MigrateError,
    },
    /// The disk or the database's size limit is full: nothing more can be recorded.
    #[error("the run database is full (disk or size limit): {0}")]
    Full(sqlx::Error),
    /// The database refuses writes (read-only file or file system).
    #[error("the run database is read-only: {0}")]
    ReadOnly(sqlx::Error),
    /// Any other database error.
    #[error("run database: {0}")]
    Database(sqlx::Error),
    /// No run has this id.
    #[error("no run {0}")]
    NoRun(RunId),
    /// The run is still being recorded.
    #[error("run {0} is still running")]
    Running(RunId),
    /// A stored chunk does not decode.
    #[error("run {run}, chunk {seq}: {source}")]
    Chunk {
        /// The run.
        run: RunId,
        /// The chunk's sequence number.
        seq: i64,
        /// Why.
        source: CodecError,
    },
    /// Writing an export failed (the client went away, the disk is full).
    #[error("writing the export: {0}")]
    Export(std::io::Error),
    /// A stored JSON column does not parse.
    #[error("run database: bad JSON in {0}")]
    Json(&'static str),
}

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        // SQLite's primary result codes: 13 SQLITE_FULL, 8 SQLITE_READONLY.
        let code = e
            .as_database_error()
            .and_then(|d| d.code())
            .and_then(|c| c.parse::<i32>().ok())
            .map(|c| c & 0xff);
        match code {
            Some(13) => StoreError::Full(e),
            Some(8) => StoreError::ReadOnly(e),
            _ => StoreError::Database(e),
        }
    }
}

/// How a run ended, or that it has not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Being recorded.
    Running,
    /// The whole track was followed.
    Completed,
    /// Stopped by an operator.
    Stopped,
    /// Ended by a fault.
    Faulted,
    /// Cut short by a crash of the service; readable up to its last chunk.
    Aborted,
}

impl Outcome {
    /// The name stored and shown in the API.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Running => "running",
            Outcome::Completed => "completed",
            Outcome::Stopped => "stopped",
            Outcome::Faulted => "faulted",
            Outcome::Aborted => "aborted",
        }
    }

    fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "running" => Outcome::Running,
            "completed" => Outcome::Completed,
            "stopped" => Outcome::Stopped,
            "faulted" => Outcome::Faulted,
            "aborted" => Outcome::Aborted,
            _ => return None,
        })
    }
}

/// How much an event matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// A record (an operator command, a mode change).
    Info,
    /// Worth a look.
    Warning,
    /// A limit was hit; the loop goes on.
    Alarm,
    /// The loop stopped the motion.
    Fault,
}

impl Severity {
    fn name(self) -> &'static str {
        match self {
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Alarm => "alarm",
            Severity::Fault => "fault",
        }
    }

    fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "info" => Severity::Info,
            "warning" => Severity::Warning,
            "alarm" => Severity::Alarm,
            "fault" => Severity::Fault,
            _ => return None,
        })
    }
}

/// What a new run is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewRun {
    /// The operator's label.
    pub label: String,
    /// The observation as requested (JSON).
    pub parameters: serde_json::Value,
    /// The hardware profile's name.
    pub profile: String,
    /// The gains in force at the start (JSON).
    pub gains: serde_json::Value,
}

/// An event to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewEvent {
    /// Run time, s; `None` when the event is not tied to a tick.
    pub t_s: Option<f64>,
    /// What kind (the service's `EventBody` kind): `run_started`, `mode_changed`,
    /// `command`, `faulted`, …
    pub kind: String,
    /// How much it matters.
    pub severity: Severity,
    /// One line for the operator.
    pub message: String,
    /// Anything else (JSON object).
    pub details: serde_json::Value,
}

// A run's parameters, gains and event details are JSON the service writes; the recorder
// stores them as they come. Their schemas are the service's, which its OpenAPI document
// registers under these names (a name it does not register is a dangling reference,
// which the document's validator in `make api-fuzz` refuses).
fn run_parameters_schema() -> RefOr<Schema> {
    RefOr::Ref(Ref::from_schema_name("RunParameters"))
}

fn run_gains_schema() -> RefOr<Schema> {
    RefOr::Ref(Ref::from_schema_name("GainsSettings"))
}

fn event_details_schema() -> RefOr<Schema> {
    RefOr::Ref(Ref::from_schema_name("EventBody"))
}

/// A stored run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunRecord {
    /// The id.
    #[schema(value_type = i64)]
    pub id: RunId,
    /// The operator's label.
    pub label: String,
    /// The observation as requested.
    #[schema(schema_with = run_parameters_schema)]
    pub parameters: serde_json::Value,
    /// The hardware profile's name.
    pub profile: String,
    /// The gains at the start.
    #[schema(schema_with = run_gains_schema)]
    pub gains: serde_json::Value,
    /// Start, Unix epoch ms.
    pub started_at_ms: i64,
    /// End, Unix epoch ms; `null` while running.
    #[schema(required = true)]
    pub ended_at_ms: Option<i64>,
    /// How it ended.
    pub outcome: Outcome,
    /// Summary metrics, once finished (`null` while running and after a crash).
    #[schema(value_type = Option<feedtrack_sim::metrics::Metrics>, required = true)]
    pub metrics: Option<serde_json::Value>,
    /// Ticks stored.
    pub ticks: i64,
    /// Bytes of compressed telemetry stored.
    pub telemetry_bytes: i64,
}

/// A stored event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EventRecord {
    /// The event's id (increasing in the order recorded).
    pub id: i64,
    /// Run time, s; `null` when the event is not tied to a tick.
    #[schema(required = true)]
    pub t_s: Option<f64>,
    /// Wall clock, Unix epoch ms.
    pub at_ms: i64,
    /// What kind.
    pub kind: String,
    /// How much it matters.
    pub severity: Severity,
    /// One line.
    pub message: String,
    /// The event whole, as the stream sent it.
    #[schema(schema_with = event_details_schema)]
    pub details: serde_json::Value,
}

/// A run with its events.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunDetail {
    /// The run.
    #[serde(flatten)]
    pub run: RunRecord,
    /// Its events, in the order recorded.
    pub events: Vec<EventRecord>,
}

/// One page of the runs list, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunsPage {
    /// The runs on this page.
    pub runs: Vec<RunRecord>,
    /// Runs in all.
    pub total: i64,
    /// Runs skipped before this page.
    pub offset: i64,
    /// Page size asked for.
    pub limit: i64,
}

/// Options of [`Store::open_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StoreOptions {
    /// A cap on the database's size, bytes (rounded down to whole pages): a run that
    /// reaches it gets [`StoreError::Full`] instead of filling the control computer's
    /// disk. `None`: no cap beyond the disk.
    pub max_size_bytes: Option<u64>,
}

/// The run database.
#[derive(Debug, Clone)]
pub struct Store {
    pool: SqlitePool,
    path: PathBuf,
}

#[derive(FromRow)]
struct RunRow {
    id: i64,
    label: String,
    parameters: String,
    profile: String,
    gains: String,
    started_at_ms: i64,
    ended_at_ms: Option<i64>,
    outcome: String,
    metrics: Option<String>,
    ticks: i64,
    telemetry_bytes: i64,
}

#[derive(FromRow)]
struct EventRow {
    id: i64,
    t_s: Option<f64>,
    at_ms: i64,
    kind: String,
    severity: String,
    message: String,
    details: String,
}

const RUN_COLUMNS: &str = "SELECT r.id, r.label, r.parameters, r.profile, r.gains, \
     r.started_at_ms, r.ended_at_ms, r.outcome, r.metrics, \
     COALESCE((SELECT SUM(ticks) FROM telemetry_chunks c WHERE c.run_id = r.id), 0) AS ticks, \
     COALESCE((SELECT SUM(LENGTH(data)) FROM telemetry_chunks c WHERE c.run_id = r.id), 0) \
     AS telemetry_bytes FROM runs r";

fn json(text: &str, what: &'static str) -> Result<serde_json::Value, StoreError> {
    serde_json::from_str(text).map_err(|_| StoreError::Json(what))
}

impl TryFrom<RunRow> for RunRecord {
    type Error = StoreError;
    fn try_from(r: RunRow) -> Result<Self, StoreError> {
        Ok(RunRecord {
            id: r.id,
            label: r.label,
            parameters: json(&r.parameters, "runs.parameters")?,
            profile: r.profile,
            gains: json(&r.gains, "runs.gains")?,
            started_at_ms: r.started_at_ms,
            ended_at_ms: r.ended_at_ms,
            outcome: Outcome::from_name(&r.outcome).ok_or(StoreError::Json("runs.outcome"))?,
            metrics: r
                .metrics
                .as_deref()
                .map(|m| json(m, "runs.metrics"))
                .transpose()?,
            ticks: r.ticks,
            telemetry_bytes: r.telemetry_bytes,
        })
    }
}

impl TryFrom<EventRow> for EventRecord {
    type Error = StoreError;
    fn try_from(e: EventRow) -> Result<Self, StoreError> {
        Ok(EventRecord {
            id: e.id,
            t_s: e.t_s,
            at_ms: e.at_ms,
            kind: e.kind,
            severity: Severity::from_name(&e.severity)
                .ok_or(StoreError::Json("events.severity"))?,
            message: e.message,
            details: json(&e.details, "events.details")?,
        })
    }
}

/// Now, Unix epoch ms.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

impl Store {
    /// Opens (creating if needed) the database file at `path`, applies the migrations
    /// and closes every run a crash left `running` as `aborted`.
    pub async fn open(path: &Path) -> Result<Store, StoreError> {
        Self::open_with(path, StoreOptions::default()).await
    }

    /// [`Store::open`] with options.
    pub async fn open_with(path: &Path, options: StoreOptions) -> Result<Store, StoreError> {
        let open_error = |source| StoreError::Open {
            path: path.to_owned(),
            source,
        };
        let mut connect = SqliteConnectOptions::from_str("sqlite:")
            .map_err(open_error)?
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            // FULL in WAL mode syncs each commit: a committed chunk survives a power
            // cut too, at one fsync per second of telemetry.
            .synchronous(SqliteSynchronous::Full)
            .foreign_keys(true)
            .busy_timeout(Duration::from_secs(5));
        if let Some(bytes) = options.max_size_bytes {
            // The default page size; max_page_count counts pages.
            connect = connect.pragma("max_page_count", (bytes / 4096).max(1).to_string());
        }
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(connect)
            .await
            .map_err(open_error)?;
        sqlx::migrate!("../../migrations")
            .run(&pool)
            .await
            .map_err(|source| StoreError::Migrate {
                path: path.to_owned(),
                source,
            })?;
        let store = Store {
            pool,
            path: path.to_owned(),
        };
        store.abort_open_runs().await?;
        Ok(store)
    }

    /// The connection pool, for the other tables in the same file (tokens, audit).
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the connections (waits for them to finish).
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// Marks every `running` run `aborted` (a crash cut it short) and records why.
    ///
    /// It writes even when no run is open (the time of opening), so that a database
    /// that cannot be written is refused here, at start-up, and not at the first chunk.
    async fn abort_open_runs(&self) -> Result<u64, StoreError> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let open: Vec<i64> = sqlx::query("SELECT id FROM runs WHERE outcome = 'running'")
            .fetch_all(&mut *tx)
            .await?
            .iter()
            .map(|r| r.get::<i64, _>(0))
            .collect();
        let now = now_ms();
        sqlx::query(
            "INSERT INTO store_meta (key, value) VALUES ('last_opened_at_ms', ?) \
             ON CONFLICT (key) DO UPDATE SET value = excluded.value",
        )
        .bind(now.to_string())
        .execute(&mut *tx)
        .await?;
        for id in &open {
            sqlx::query("UPDATE runs SET outcome = 'aborted', ended_at_ms = ? WHERE id = ?")
                .bind(now)
                .bind(id)
                .execute(&mut *tx)
                .await?;
            sqlx::query(
                "INSERT INTO events (run_id, t_s, at_ms, kind, severity, message, details) \
                 VALUES (?, NULL, ?, 'recorder', 'warning', ?, '{}')",
            )
            .bind(id)
            .bind(now)
            .bind("run found open at start-up (the service stopped without closing it): aborted")
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(open.len() as u64)
    }

    /// Creates a run in state `running`; returns its id.
    pub async fn create_run(&self, run: &NewRun) -> Result<RunId, StoreError> {
        let r = sqlx::query(
            "INSERT INTO runs (label, parameters, profile, gains, started_at_ms, outcome) \
             VALUES (?, ?, ?, ?, ?, 'running')",
        )
        .bind(&run.label)
        .bind(run.parameters.to_string())
        .bind(&run.profile)
        .bind(run.gains.to_string())
        .bind(now_ms())
        .execute(&self.pool)
        .await?;
        Ok(r.last_insert_rowid())
    }

    /// Stores one encoded chunk in its own transaction.
    pub async fn write_chunk(
        &self,
        run: RunId,
        seq: i64,
        first_t_s: f64,
        ticks: usize,
        data: &[u8],
    ) -> Result<(), StoreError> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        sqlx::query(
            "INSERT INTO telemetry_chunks (run_id, seq, first_t_s, ticks, data) \
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(run)
        .bind(seq)
        .bind(first_t_s)
        .bind(ticks as i64)
        .bind(data)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Encodes `rows` and stores them as chunk `seq` of `run`.
    pub async fn append_rows(&self, run: RunId, seq: i64, rows: &[Row]) -> Result<(), StoreError> {
        let Some(first) = rows.first() else {
            return Ok(());
        };
        let blob = codec::encode(rows);
        self.write_chunk(run, seq, first[0], rows.len(), &blob)
            .await
    }

    /// The next free chunk sequence number of a run.
    pub async fn next_seq(&self, run: RunId) -> Result<i64, StoreError> {
        let r =
            sqlx::query("SELECT COALESCE(MAX(seq) + 1, 0) FROM telemetry_chunks WHERE run_id = ?")
                .bind(run)
                .fetch_one(&self.pool)
                .await?;
        Ok(r.get::<i64, _>(0))
    }

    /// Records an event of a run.
    pub async fn append_event(&self, run: RunId, event: &NewEvent) -> Result<i64, StoreError> {
        let r = sqlx::query(
            "INSERT INTO events (run_id, t_s, at_ms, kind, severity, message, details) \
             VALUES (?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(run)
        .bind(event.t_s.filter(|t| t.is_finite()))
        .bind(now_ms())
        .bind(&event.kind)
        .bind(event.severity.name())
        .bind(&event.message)
        .bind(event.details.to_string())
        .execute(&self.pool)
        .await?;
        if r.rows_affected() == 0 {
            return Err(StoreError::NoRun(run));
        }
        Ok(r.last_insert_rowid())
    }

    /// Closes a run with its outcome and summary metrics.
    pub async fn finish_run(
        &self,
        run: RunId,
        outcome: Outcome,
        metrics: &serde_json::Value,
    ) -> Result<(), StoreError> {
        let r =
            sqlx::query("UPDATE runs SET outcome = ?, ended_at_ms = ?, metrics = ? WHERE id = ?")
                .bind(outcome.name())
                .bind(now_ms())
                .bind(metrics.to_string())
                .bind(run)
                .execute(&self.pool)
                .await?;
        if r.rows_affected() == 0 {
            return Err(StoreError::NoRun(run));
        }
        Ok(())
    }

    /// One page of runs, newest first. `limit` is clamped to 1..=1000.
    pub async fn list_runs(&self, offset: i64, limit: i64) -> Result<RunsPage, StoreError> {
        let limit = limit.clamp(1, 1000);
        let offset = offset.max(0);
        let total: i64 = sqlx::query("SELECT COUNT(*) FROM runs")
            .fetch_one(&self.pool)
            .await?
            .get(0);
        let rows: Vec<RunRow> = sqlx::query_as(sqlx::AssertSqlSafe(format!(
            "{RUN_COLUMNS} ORDER BY r.id DESC LIMIT ? OFFSET ?"
        )))
        .bind(limit)
        .bind(offset)
        .fetch_all(&self.pool)
        .await?;
        Ok(RunsPage {
            runs: rows
                .into_iter()
                .map(RunRecord::try_from)
                .collect::<Result<_, _>>()?,
            total,
            offset,
            limit,
        })
    }

    /// One run with its events.
    pub async fn get_run(&self, run: RunId) -> Result<RunDetail, StoreError> {
        let row: Option<RunRow> =
            sqlx::query_as(sqlx::AssertSqlSafe(format!("{RUN_COLUMNS} WHERE r.id = ?")))
                .bind(run)
                .fetch_optional(&self.pool)
                .await?;
        let run_record = RunRecord::try_from(row.ok_or(StoreError::NoRun(run))?)?;
        let events: Vec<EventRow> = sqlx::query_as(
            "SELECT id, t_s, at_ms, kind, severity, message, details FROM events \
             WHERE run_id = ? ORDER BY id",
        )
        .bind(run)
        .fetch_all(&self.pool)
        .await?;
        Ok(RunDetail {
            run: run_record,
            events: events
                .into_iter()
                .map(EventRecord::try_from)
                .collect::<Result<_, _>>()?,
        })
    }

    /// Deletes a finished run with its telemetry and events.
    pub async fn delete_run(&self, run: RunId) -> Result<(), StoreError> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let outcome: Option<String> = sqlx::query("SELECT outcome FROM runs WHERE id = ?")
            .bind(run)
            .fetch_optional(&mut *tx)
            .await?
            .map(|r| r.get(0));
        match outcome.as_deref() {
            None => return Err(StoreError::NoRun(run)),
            Some("running") => return Err(StoreError::Running(run)),
            Some(_) => {}
        }
        // Explicit deletes, not only the cascade: they hold even on a connection
        // where foreign keys were left off.
        for sql in [
            "DELETE FROM telemetry_chunks WHERE run_id = ?",
            "DELETE FROM events WHERE run_id = ?",
            "DELETE FROM runs WHERE id = ?",
        ] {
            sqlx::query(sql).bind(run).execute(&mut *tx).await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Up to `limit` chunks of a run from sequence number `from_seq` on, in order:
    /// `(seq, compressed bytes)`.
    pub async fn chunks(
        &self,
        run: RunId,
        from_seq: i64,
        limit: i64,
    ) -> Result<Vec<(i64, Vec<u8>)>, StoreError> {
        let rows = sqlx::query(
            "SELECT seq, data FROM telemetry_chunks WHERE run_id = ? AND seq >= ? \
             ORDER BY seq LIMIT ?",
        )
        .bind(run)
        .bind(from_seq)
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .into_iter()
            .map(|r| (r.get::<i64, _>(0), r.get::<Vec<u8>, _>(1)))
            .collect())
    }

    /// Whether a run exists.
    pub async fn run_exists(&self, run: RunId) -> Result<bool, StoreError> {
        Ok(sqlx::query("SELECT 1 FROM runs WHERE id = ?")
            .bind(run)
            .fetch_optional(&self.pool)
            .await?
            .is_some())
    }

    /// Every decoded row of a run, in order (for tests and small runs; the CSV
    /// export streams instead).
    pub async fn read_rows(&self, run: RunId) -> Result<Vec<Row>, StoreError> {
        let mut out = Vec::new();
        let mut next = 0;
        loop {
            let page = self.chunks(run, next, 16).await?;
            let Some(&(last, _)) = page.last() else {
                return Ok(out);
            };
            for (seq, blob) in &page {
                codec::decode_into(blob, &mut out).map_err(|source| StoreError::Chunk {
                    run,
                    seq: *seq,
                    source,
                })?;
            }
            next = last + 1;
        }
    }
}
