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

use nalgebra::{Isometry3, Vector6};

/// A rigid pose (rotation and translation, metres) of a body in the frame of its parent.
pub type Pose = Isometry3<f64>;

/// Six leg or cable lengths, one per actuator, in metres (velocities in m/s and
/// accelerations in m/s² use the same type where the documentation says so).
pub type Legs = Vector6<f64>;

pub mod aipid;
pub mod cable_robot;
pub mod catenary;
pub mod controller;
pub mod executive;
pub mod frames;
pub mod hexapod;
pub mod limits;
pub mod predictor;
pub mod stewart;
pub mod td;
pub mod telemetry;
pub mod trajectory;
