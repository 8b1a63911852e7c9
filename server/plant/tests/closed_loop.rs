//! The control crate's controller driving the plant: with the default calibration
//! errors the cabin misses its track by centimetres, as in the paper, while the Stewart
//! platform holds the feed to a fraction of a millimetre.

mod common;

use feedtrack_control::controller::{Controller, ControllerConfig};
use feedtrack_control::frames::axis_angle_between;
use feedtrack_control::trajectory::Track;
use feedtrack_plant::{Plant, PlantConfig};

/// Errors of one closed-loop run.
#[derive(Debug, Default)]
struct Errors {
    cabin_rms_m: f64,
    cabin_max_m: f64,
    cabin_z_max_m: f64,
    cabin_tilt_max_rad: f64,
    feed_rms_m: f64,
    feed_max_m: f64,
    feed_point_max_rad: f64,
    feed_point_rms_rad: f64,
    faults: usize,
}

/// Runs `seconds` of the paper's track at 1 kHz from its start, skipping the first
/// `settle_s` in the statistics.
fn run(config: &PlantConfig, control: ControllerConfig, seconds: f64, settle_s: f64) -> Errors {
    let track = Track::paper();
    let (_, cables, legs) = common::start();
    let (pose, _, _) = common::start();
    let mut plant = Plant::new(config, 11, &cables, &legs, &pose).expect("plant starts");
    let mut controller = Controller::new(control, track, &legs).expect("controller starts");
    let home = *controller.stewart();
    let ticks = (seconds * 1000.0).round() as usize;
    let mut e = Errors::default();
    let (mut cabin_sq, mut feed_sq, mut point_sq, mut n) = (0.0, 0.0, 0.0, 0usize);
    for _ in 0..ticks {
        plant.step(0.001);
        let t = plant.time_s();
        let out = controller.tick(&common::tick_input(&mut plant));
        if out.fault.is_some() {
            // Before the first tracker sample arrives (2 ms of latency) there is
            // nothing to control with; the drives hold.
            e.faults += 1;
            continue;
        }
        plant.command_legs(&out.leg_cmd);
        plant.command_winches(&out.cable_cmd);
        if t < settle_s {
            continue;
        }
        let cabin_des = track.nominal_cabin_pose_at(t, &home.home);
        let cabin = plant.cabin_true();
        let dc = cabin.translation.vector - cabin_des.translation.vector;
        let feed_des = track.nominal_feed_pose_at(t);
        let feed = plant.feed_true();
        let df = (feed.translation.vector - feed_des.translation.vector).norm();
        cabin_sq += dc.norm_squared();
        feed_sq += df * df;
        n += 1;
        e.cabin_max_m = e.cabin_max_m.max(dc.norm());
        e.cabin_z_max_m = e.cabin_z_max_m.max(dc.z.abs());
        e.cabin_tilt_max_rad = e
            .cabin_tilt_max_rad
            .max(axis_angle_between(&cabin, &cabin_des));
        e.feed_max_m = e.feed_max_m.max(df);
        let point = axis_angle_between(&feed, &feed_des);
        point_sq += point * point;
        e.feed_point_max_rad = e.feed_point_max_rad.max(point);
    }
    e.cabin_rms_m = (cabin_sq / n as f64).sqrt();
    e.feed_rms_m = (feed_sq / n as f64).sqrt();
    e.feed_point_rms_rad = (point_sq / n as f64).sqrt();
    e
}

fn report(name: &str, e: &Errors) {
    println!(
        "{name}: cabin RMS {:.1} mm, max {:.1} mm (|Z| max {:.1} mm), tilt max {:.3}°; \
         feed RMS {:.3} mm, max {:.3} mm, pointing RMS {:.4}°, max {:.4}°; {} faulted ticks",
        e.cabin_rms_m * 1e3,
        e.cabin_max_m * 1e3,
        e.cabin_z_max_m * 1e3,
        e.cabin_tilt_max_rad.to_degrees(),
        e.feed_rms_m * 1e3,
        e.feed_max_m * 1e3,
        e.feed_point_rms_rad.to_degrees(),
        e.feed_point_max_rad.to_degrees(),
        e.faults
    );
}

#[test]
fn the_cabin_misses_by_centimetres_and_the_feed_is_held_to_a_fraction_of_a_millimetre() {
    let e = run(
        &PlantConfig::fifty_metre_model(),
        ControllerConfig::fifty_metre_model(),
        60.0,
        2.0,
    );
    report("default calibration, 60 s", &e);
    assert!(
        e.faults <= 2,
        "only the ticks before the first sample fault"
    );
    assert!(
        e.cabin_z_max_m > 0.02,
        "the paper's cabin misses in Z by more than 2 cm"
    );
    assert!(
        e.cabin_max_m < 0.06,
        "but stays inside the platform's reach"
    );
    let tilt = e.cabin_tilt_max_rad.to_degrees();
    assert!(
        tilt > 0.3 && tilt < 1.2,
        "cabin tilt {tilt}°: the paper's is up to 0.8°"
    );
    assert!(
        e.feed_rms_m < 1e-3,
        "feed RMS {} m within the 4 mm specification",
        e.feed_rms_m
    );
    assert!(
        e.feed_rms_m < 0.1 * e.cabin_rms_m,
        "the platform removes most of the cabin's error"
    );
    // The Stewart joint errors the controller cannot see leave a pointing bias of a few
    // hundredths of a degree; RMS is what the specification bounds.
    assert!(
        e.feed_point_rms_rad.to_degrees() < 0.0667,
        "pointing RMS within the specification"
    );
    assert!(e.feed_point_max_rad.to_degrees() < 0.15);
}

/// On flexible cables the cabin is coupled to the cables' own transverse modes (about
/// 1–3 Hz, damped only by β·ω/2), and the platform's reaction on the cabin, fed back
/// through the loop's delay, pumps energy into them: the damping that holds the loop
/// on quasi-static catenaries is not enough. The finding, kept as a test until the
/// loop damps the cabin itself.
#[test]
fn on_chain_cables_the_loop_as_it_is_needs_twice_the_damping_the_catenaries_need() {
    let mut config = PlantConfig::fifty_metre_model();
    let control = ControllerConfig::fifty_metre_model;
    let catenaries = run(&config, control(), 60.0, 2.0);
    config.dynamics.cable_segments = 16;
    let chains = run(&config, control(), 60.0, 2.0);
    config.dynamics.cable_damping_s *= 2.0;
    let damped = run(&config, control(), 60.0, 2.0);
    report("quasi-static catenaries, β = 5 ms, 60 s", &catenaries);
    report("chains of 16 segments, β = 5 ms, 60 s", &chains);
    report("chains of 16 segments, β = 10 ms, 60 s", &damped);
    assert!(catenaries.faults <= 2 && catenaries.feed_rms_m < 1e-3);
    assert!(
        chains.faults > 1000,
        "on chains at β = 5 ms the loop rings until it faults: {} faulted ticks",
        chains.faults
    );
    assert!(damped.faults <= 2, "at β = 10 ms it holds");
    // Within the paper's 4 mm specification, but several times the catenaries' error.
    assert!(
        damped.feed_rms_m < 4e-3 && damped.feed_rms_m > 2.0 * catenaries.feed_rms_m,
        "feed RMS {} m against {} m on catenaries",
        damped.feed_rms_m,
        catenaries.feed_rms_m
    );
}
