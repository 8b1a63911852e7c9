//! The real-time side of the console: the control loop on its own thread, its device
//! drivers, its mode machine, and the lock-free channels to the rest of the program.
//!
//! - [`drivers`]: one trait per device role; [`sim_drivers`] serves them all from one
//!   simulated plant.
//! - [`mode`]: the mode state machine ([`mode::Machine`]) — idle, tracking, stopping,
//!   fault, E-stopped.
//! - [`commands`]: commands in, replies and events out.
//! - [`runner`]: the loop — absolute deadlines, lateness, telemetry out.
//! - [`realtime_thread`]: SCHED_FIFO, pinning, sleep-then-spin.
//! - [`lateness`]: the lateness histogram and its snapshots.
//! - [`handle`]: [`RtHandle`], what the service holds.

pub mod commands;
pub mod drivers;
pub mod handle;
pub mod lateness;
pub mod mode;
pub mod realtime_thread;
pub mod runner;
pub mod sim_drivers;

pub use commands::{Command, Event, ModeKind, Refusal, RunOutcome, StartRequest};
pub use handle::{RequestError, RtHandle};
pub use runner::{CountersSnapshot, LoopConfig, RtSample, Status};
pub use sim_drivers::{SimFaults, SimOptions};
