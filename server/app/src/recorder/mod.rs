//! The recorder: every telemetry sample of every run, with the run's parameters,
//! outcome, metrics and event log, in SQLite (DESIGN.md §6–7).
//!
//! - [`schema`]: the quantisation step of each telemetry column and why;
//! - [`codec`]: compressed columnar chunks of a second of ticks (≤ 200 bytes a tick).

pub mod codec;
pub mod schema;
