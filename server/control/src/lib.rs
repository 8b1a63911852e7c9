//! The pure control library of feedtrack.
//!
//! Everything the real-time tick computes lives here: frames and the astronomical
//! track, Stewart-platform and cable kinematics, Han's tracking differentiator, the
//! cabin predictors, the adaptive-interaction supervisor and command shaping.
//!
//! This crate does no I/O, starts no threads, takes no locks, and allocates nothing
//! after construction of its types. Quantities are SI (metres, radians, seconds,
//! newtons) throughout; the unit of every field is written in its documentation.
#![deny(missing_docs)]
