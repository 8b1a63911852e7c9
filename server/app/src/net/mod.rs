//! What crosses the network between the console and the device nodes (the paper's
//! measurement, macro and micro computers): the wire format in [`wire`], and the gate
//! that keeps a stale or reordered message from being used as fresh in [`fresh`].

pub mod fresh;
pub mod wire;
