//! Shared set-up of the plant's integration tests: the plant started in equilibrium at
//! the start of the paper's track, as the controller's model commands it.

#![allow(dead_code)]

use feedtrack_control::cable_robot::Wrench;
use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::stewart::Stewart;
use feedtrack_control::trajectory::Track;
use feedtrack_control::{Legs, Pose};
use feedtrack_plant::{Plant, PlantConfig};

/// The nominal cabin pose at the track's start, the model's cable commands for it and
/// the home leg lengths.
pub fn start() -> (Pose, Legs, Legs) {
    let control = ControllerConfig::fifty_metre_model();
    let stewart = Stewart::new(&control.stewart);
    let pose = Track::paper().nominal_cabin_pose_at(0.0, &stewart.home);
    let cables = control
        .cables
        .sag_compensated(&pose, &Wrench::zeros(), None)
        .expect("the track's start is reachable")
        .unstretched_m;
    (pose, cables, Legs::repeat(stewart.home_length_m))
}

/// A plant of `config` started at the track's start.
pub fn plant(config: &PlantConfig, seed: u64) -> Plant {
    let (pose, cables, legs) = start();
    Plant::new(config, seed, &cables, &legs, &pose).expect("the plant starts")
}
