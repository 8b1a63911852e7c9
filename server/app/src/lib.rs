//! The `feedtrack` binary's library: the command line, hardware profiles, track
//! preflight and batch simulation. `main.rs` only calls [`cli::run`].

pub mod cli;
pub mod experiment;
pub mod machine;
pub mod net;
pub mod preflight;
pub mod profile;
pub mod recorder;
pub mod rt;
pub mod service;
pub mod sim;
pub mod simulate;
pub mod utc;
pub mod workspace_map;
