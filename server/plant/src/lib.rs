//! The simulated hardware of feedtrack.
//!
//! The cabin on six elastic, sagging cables, the winches, the Stewart actuators and the
//! laser tracker, as described in `DESIGN.md` §4. Not yet built: the crate exists so the
//! workspace has its final shape.
#![deny(missing_docs)]
