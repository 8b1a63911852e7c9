//! The real-time side of the console: the control loop on its own thread, its device
//! drivers, its mode machine, and the lock-free channels to the rest of the program.
//!
//! The invariant of this crate: nothing on the loop's thread allocates, locks, logs,
//! awaits or touches a file or socket once it ticks (`tests/rt/alloc.rs` counts
//! allocations). It links no async runtime, no database and no HTTP
//! (`tools/check-layers.py` keeps it so); devices on the network come in
//! through the driver traits, from the bus crate.
//!
//! - [`drivers`]: one trait per device role; [`sim_drivers`] serves them all from one
//!   simulated plant.
//! - [`mode`]: the mode state machine ([`mode::Machine`]) — idle, tracking, stopping,
//!   fault, E-stopped.
//! - [`alarms`]: the alarm catalogue and the loop's debounced alarm edges.
//! - [`guard`]: guarded gain changes, rolled back when the legs track badly.
//! - [`commands`]: commands in, replies and events out.
//! - [`runner`]: the loop — commands in, a tick of the mode machine, telemetry out.
//! - [`ticker`]: [`ticker::Ticker`], the absolute deadlines and lateness of every
//!   real-time loop (this one and a device node's plant thread).
//! - [`realtime_thread`]: SCHED_FIFO, pinning, sleep-then-spin.
//! - [`lateness`]: the lateness histogram and its snapshots.
//! - [`handle`]: [`RtHandle`], what the service holds.
//! - [`bus_report`]: what the console shows of a device bus, without linking it.
//! - [`wall_clock`]: Unix time in ns, the clock every device stamps its messages with.
//!
//! ```no_run
//! use feedtrack_profile::Profile;
//! use feedtrack_rt::{LoopConfig, RtHandle, SimOptions};
//! use feedtrack_control::trajectory::Track;
//!
//! let profile = Profile::default_sim();
//! let rt = RtHandle::spawn(&profile, LoopConfig::default(), SimOptions::default())?;
//! let mut telemetry = rt.take_telemetry().unwrap(); // drain it on a thread of its own
//! // Preflight and controller construction happen here, off the loop's thread.
//! let start = rt.prepare_start(1, *rt.controller_config(), Track::paper(), 5.0)?;
//! rt.start(start)?; // Err(RequestError::Refused(..)) says why not
//! while let Ok(sample) = telemetry.pop() {
//!     let _ = (sample.mode, sample.run_id, sample.sample.hour_angle_rad);
//! }
//! println!("{:?} {:?}", rt.counters(), rt.lateness());
//! rt.stop()?;
//! let report = rt.shutdown(); // controlled stop, then join
//! # let _ = report;
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod alarms;
pub mod bus_report;
pub mod commands;
pub mod drivers;
pub mod gain_set;
pub mod guard;
pub mod handle;
pub mod lateness;
pub mod mode;
pub mod realtime_thread;
pub mod runner;
pub mod sim_drivers;
pub mod ticker;
pub mod wall_clock;

pub use commands::{Command, Event, ModeKind, Refusal, RunOutcome, StartRequest};
pub use gain_set::GainSet;
pub use handle::{RequestError, RtHandle};
pub use runner::{CountersSnapshot, LoopConfig, RtSample, Status};
pub use sim_drivers::{SimFaults, SimOptions};
