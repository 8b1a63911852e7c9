//! The recorder: every telemetry sample of every run, with the run's parameters,
//! outcome, metrics and event log, in SQLite (DESIGN.md §6–7).
//!
//! - [`schema`]: the quantisation step of each telemetry column and why;
//! - [`codec`]: compressed columnar chunks of a second of ticks (≤ 200 bytes a tick);
//! - [`store`]: the database ([`Store`]): runs, chunks, events, paging, deletion, and
//!   closing runs a crash left open as `aborted`;
//! - [`writer`]: the batching task ([`Recorder`]) the service feeds from the
//!   real-time loop's telemetry queue;
//! - [`export`]: a run's telemetry as CSV, streamed chunk by chunk.

pub mod codec;
pub mod export;
pub mod schema;
pub mod store;
pub mod writer;

pub use export::{CsvExport, export_csv};
pub use store::{
    EventRecord, NewEvent, NewRun, Outcome, RunDetail, RunId, RunRecord, RunsPage, Severity, Store,
    StoreError, StoreOptions,
};
pub use writer::{Recorder, RecorderConfig, RecorderError, RecorderStats};
