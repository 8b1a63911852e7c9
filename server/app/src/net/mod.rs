//! What crosses the network between the console and the device nodes (the paper's
//! measurement, macro and micro computers): the wire format in [`wire`], the gate that
//! keeps a stale or reordered message from being used as fresh in [`fresh`], the clock
//! offset estimate in [`clock`], when a node plays the leg commands in [`playout`], the
//! Zenoh session, keys and outbox in [`bus`], and the device node (`feedtrack node`) in
//! [`node`].

pub mod bus;
pub mod clock;
pub mod fresh;
pub mod node;
pub mod playout;
pub mod wire;
