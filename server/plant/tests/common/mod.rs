//! Shared set-up of the plant's integration tests: the plant started in equilibrium at
//! the start of the paper's track, as the controller's model commands it.

#![allow(dead_code)]

use feedtrack_control::cable_robot::Wrench;
use feedtrack_control::controller::{ControllerConfig, TickInput};
use feedtrack_control::stewart::Stewart;
use feedtrack_control::telemetry::unknown_pose;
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

/// What the controller is given at a tick from `plant` as it stands: the newest tracker
/// sample, the encoders, the cable tensions, and the true feed for its telemetry (the
/// true cabin is left unknown, as a console has it).
pub fn tick_input(plant: &mut Plant) -> TickInput {
    TickInput {
        t_s: plant.time_s(),
        cabin: plant.take_tracker_sample(),
        legs: plant.leg_feedback(),
        feed_true: plant.feed_true(),
        cabin_true: unknown_pose(),
        cable_tensions_n: Some(plant.cable_tensions_n()),
        legs_lag_ticks: 0,
        legs_steps: 1,
    }
}

/// The frequency, Hz, of the strongest line of `x` (sampled every `dt_s`) between `lo`
/// and `hi`, under a Hann window: a scan, then a golden-section search.
pub fn strongest_line_hz(x: &[f64], dt_s: f64, lo: f64, hi: f64) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, v) in x.iter().enumerate() {
            let w = 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (n - 1) as f64).cos();
            let phase = std::f64::consts::TAU * f * i as f64 * dt_s;
            re += w * (v - mean) * phase.cos();
            im -= w * (v - mean) * phase.sin();
        }
        re * re + im * im
    };
    let step = 0.02;
    let mut best = lo;
    let mut f = lo;
    while f <= hi {
        if power(f) > power(best) {
            best = f;
        }
        f += step;
    }
    let (mut a, mut b) = (best - step, best + step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if power(c) > power(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}
