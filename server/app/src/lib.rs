//! The `feedtrack` binary's library: the command line ([`cli`]), and the batch commands
//! that write a folder of results, [`simulate`], [`experiment`] and [`stability`]
//! (`experiment stability`). Everything
//! else lives in the crate of its kind (ARCHITECTURE.md); `main.rs` only calls
//! [`cli::run`].

pub mod args;
pub mod cli;
pub mod experiment;
pub mod simulate;
pub mod stability;
