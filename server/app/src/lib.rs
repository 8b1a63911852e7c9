//! The `feedtrack` binary's library: the command line ([`cli`]), and the two batch
//! commands that write a folder of results, [`simulate`] and [`experiment`]. Everything
//! else lives in the crate of its kind (ARCHITECTURE.md); `main.rs` only calls
//! [`cli::run`].

pub mod args;
pub mod cli;
pub mod experiment;
pub mod simulate;
