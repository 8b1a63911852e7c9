//! The recorder: every telemetry sample of every run, with the run's parameters,
//! outcome, metrics and event log, in SQLite (docs/TELEMETRY.md).
//!
//! - [`schema`]: the quantisation step of each telemetry column and why;
//! - [`codec`]: compressed columnar chunks of a second of ticks (≤ 200 bytes a tick);
//! - [`store`]: the database ([`Store`]): runs, chunks, events, paging, deletion, and
//!   closing runs a crash left open as `aborted`;
//! - [`writer`]: the batching task ([`Recorder`]) the service feeds from the
//!   real-time loop's telemetry queue;
//! - [`export`]: a run's telemetry as CSV or Parquet, streamed chunk by chunk;
//! - [`writer_lock`]: one console per database ([`WriterLock`]).
//!
//! The invariant of this crate: the loop never waits for it (samples arrive through
//! [`Recorder::try_append`], which drops and counts rather than blocks), and what it has
//! committed survives a kill at any moment. It links no HTTP and no bus.
//!
//! The service opens the [`Store`] once (which closes runs a crash left open as
//! `aborted`), starts one [`Recorder`] on it, and reads through the store:
//!
//! ```no_run
//! # async fn service(samples: Vec<feedtrack_control::telemetry::TelemetrySample>)
//! # -> anyhow::Result<()> {
//! use feedtrack_recorder::{NewRun, Outcome, Recorder, RecorderConfig, Store, export_csv};
//! let store = Store::open("runs.db".as_ref()).await?;
//! let (recorder, _task) = Recorder::start(store.clone(), RecorderConfig::default());
//! let run = recorder
//!     .create_run(NewRun {
//!         label: "3C 286".into(),
//!         parameters: serde_json::json!({"declination_deg": 30.0}),
//!         profile: "sim-50m".into(),
//!         gains: serde_json::json!({}),
//!     })
//!     .await?;
//! for s in &samples {
//!     // Never waits: a full channel counts a drop in `recorder.stats()`.
//!     recorder.try_append(run, s);
//! }
//! recorder
//!     .finish_run(run, Outcome::Completed, serde_json::json!({"feed_pos_err_rms_mm": 0.4}))
//!     .await?;
//! let page = store.list_runs(0, 20).await?;
//! export_csv(&store, page.runs[0].id, &mut std::io::stdout()).await?;
//! # Ok(())
//! # }
//! ```

pub mod codec;
pub mod export;
pub mod schema;
pub mod series;
pub mod store;
pub mod writer;
pub mod writer_lock;

pub use export::{CsvExport, ParquetExport, export_csv, export_parquet};
pub use store::{
    EventRecord, NewEvent, NewRun, Outcome, RunDetail, RunId, RunRecord, RunsPage, Severity, Store,
    StoreError, StoreOptions,
};
pub use writer::{Recorder, RecorderConfig, RecorderError, RecorderStats};
pub use writer_lock::{WriterLock, WriterLockError};
