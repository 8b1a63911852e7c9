//! The `feedtrack` binary driven as its users drive it: `serve` over real HTTP and
//! WebSocket connections on a real SQLite file, and the batch commands `simulate` and
//! `experiment`, in one test binary. Each module says what it shows.

#[path = "../common/mod.rs"]
mod common;

mod alarms;
mod alarms_gains;
mod alarms_stream;
mod api;
mod auth;
mod cert;
mod control;
mod deadlines;
mod estop_locked;
mod events;
mod experiment;
mod faults;
mod flood;
mod fuzz_commands;
mod gains;
mod hosts;
mod modes;
mod revoke;
mod runs;
mod schedule;
mod series;
mod simulate;
mod sky;
mod stability;
mod stall;
mod stream;
