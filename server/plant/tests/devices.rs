//! The plant's devices one at a time: the Stewart drives on a step, the tracker's rate,
//! latency, noise and drop-outs, and the seed.

mod common;

use feedtrack_control::Legs;
use feedtrack_control::controller::CabinSample;
use feedtrack_control::limits::{LimitsConfig, Shaper};
use feedtrack_control::stewart::{Stewart, StewartConfig};
use feedtrack_plant::PlantConfig;
use feedtrack_plant::config::WindConfig;

fn home_length() -> f64 {
    Stewart::new(&StewartConfig::default()).home_length_m
}

/// Runs a 20 mm step of leg 1 for 1.5 s, shaped or raw; returns the largest speed,
/// thrust, stroke excursion and the final true and measured lengths of leg 1.
fn leg_step(shaped: bool) -> (f64, f64, f64, f64, f64) {
    let mut plant = common::plant(&PlantConfig::fifty_metre_model(), 3);
    let home = home_length();
    let mut target = Legs::repeat(home);
    target[0] += 0.020;
    let mut shaper = Shaper::new(
        LimitsConfig::paper_actuator(home).unwrap(),
        &Legs::repeat(home),
    );
    let (mut speed, mut thrust, mut excursion) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1500 {
        let command = if shaped {
            shaper.shape(&target, 0.001).unwrap().command
        } else {
            target
        };
        plant.command_legs(&command);
        plant.step(0.001);
        speed = speed.max(plant.leg_speeds_m_per_s().amax());
        thrust = thrust.max(plant.leg_thrusts_n().amax());
        excursion = excursion.max((plant.leg_lengths_true_m() - Legs::repeat(home)).amax());
    }
    (
        speed,
        thrust,
        excursion,
        plant.leg_lengths_true_m()[0],
        plant.leg_feedback()[0],
    )
}

#[test]
fn a_leg_step_stays_within_the_actuators_limits_and_arrives() {
    let count = 0.005 / 8192.0;
    for shaped in [true, false] {
        let (speed, thrust, excursion, true_len, measured) = leg_step(shaped);
        println!(
            "shaped {shaped}: top speed {:.1} mm/s, thrust {:.0} N, excursion {:.3} mm, \
             final error {:.2} counts (true − measured {:.2} µm)",
            speed * 1e3,
            thrust,
            excursion * 1e3,
            (measured - home_length() - 0.020) / count,
            (true_len - measured) * 1e6
        );
        assert!(speed <= 0.305 + 1e-12, "speed {speed}");
        assert!(thrust <= 2670.0 + 1e-9, "thrust {thrust}");
        assert!(excursion <= 0.127, "within the stroke");
        if shaped {
            assert!(excursion < 0.0201, "overshoot {excursion}");
        }
        assert!(
            (measured - home_length() - 0.020).abs() <= 2.0 * count,
            "arrives"
        );
        // The encoder cannot see the screw's lead error (±13 µm).
        assert!((true_len - measured).abs() <= 0.013e-3 + count);
        // Readings are whole counts from the homing position.
        let counts = (measured - home_length()) / count;
        assert!((counts - counts.round()).abs() < 1e-6, "{counts}");
    }
    let (raw_speed, raw_thrust, ..) = leg_step(false);
    assert!(raw_thrust > 2669.0, "a raw 20 mm step saturates the drive");
    assert!(raw_speed > 0.3, "and runs the leg at its top speed");
}

/// A still cabin (calm, at rest) with the default tracker noise, `seconds` of samples.
fn tracker_run(
    config: &PlantConfig,
    seconds: f64,
) -> (Vec<(f64, CabinSample)>, feedtrack_plant::Plant) {
    let mut plant = common::plant(config, 21);
    let mut samples = Vec::new();
    for _ in 0..(seconds * 1000.0) as usize {
        plant.step(0.001);
        if let Some(s) = plant.take_tracker_sample() {
            samples.push((plant.time_s(), s));
        }
    }
    (samples, plant)
}

fn still() -> PlantConfig {
    let mut c = PlantConfig::fifty_metre_model();
    c.wind = WindConfig::calm();
    c
}

#[test]
fn the_tracker_samples_at_330_hz_with_the_configured_latency() {
    let mut config = still();
    config.tracker.latency_s = 0.0045;
    let (samples, _) = tracker_run(&config, 3.0);
    for w in samples.windows(2) {
        let dt = w[1].1.t_s - w[0].1.t_s;
        assert!(
            (dt - 1.0 / 330.0).abs() < 1e-9,
            "one sample per 1/330 s: {dt}"
        );
    }
    for (delivered, s) in &samples {
        let age = delivered - s.t_s;
        assert!(
            (0.0045 - 1e-9..0.0045 + 0.001 + 1e-9).contains(&age),
            "age {age}"
        );
    }
    // 3 s at 330 Hz, less the last ~4.5 ms still in flight: 990 − 1 or 2.
    assert!((988..=990).contains(&samples.len()), "{}", samples.len());
}

#[test]
fn the_trackers_noise_has_the_configured_spread() {
    let config = still();
    let (samples, plant) = tracker_run(&config, 15.0);
    let truth = plant.cabin_true();
    let range = (truth.translation.vector - config.tracker.station_m.coords).norm();
    let along = (truth.translation.vector - config.tracker.station_m.coords) / range;
    let (mut lateral, mut radial, mut angle) = (0.0, 0.0, 0.0);
    for (_, s) in &samples {
        let d = s.pose.translation.vector - truth.translation.vector;
        let r = d.dot(&along);
        radial += r * r;
        lateral += (d - along * r).norm_squared() / 2.0;
        angle += (truth.rotation.inverse() * s.pose.rotation)
            .scaled_axis()
            .norm_squared()
            / 3.0;
    }
    let n = samples.len() as f64;
    let (lateral, radial, angle) = (
        (lateral / n).sqrt(),
        (radial / n).sqrt(),
        (angle / n).sqrt(),
    );
    let t = &config.tracker;
    println!(
        "range {range:.2} m: lateral σ {:.1} µm (expected {:.1}), range σ {:.1} µm, angle σ {:.1} µrad",
        lateral * 1e6,
        t.lateral_sigma_per_m * range * 1e6,
        radial * 1e6,
        angle * 1e6
    );
    // ~5000 samples: the standard error of a σ estimate is ~1 %; the cabin's residual
    // motion at rest is far below a micron.
    assert!((lateral / (t.lateral_sigma_per_m * range) - 1.0).abs() < 0.05);
    assert!((radial / t.range_sigma_m - 1.0).abs() < 0.05);
    assert!((angle / t.angle_sigma_rad - 1.0).abs() < 0.05);
}

#[test]
fn the_tracker_loses_samples_at_the_configured_rate() {
    let mut config = still();
    config.tracker.dropout_probability = 0.2;
    let (samples, plant) = tracker_run(&config, 10.0);
    let (taken, lost) = plant.tracker_counts();
    let rate = lost as f64 / taken as f64;
    // 3300 samples: the standard error of the rate is 0.7 %.
    assert!((rate - 0.2).abs() < 0.025, "lost {rate}");
    assert!(samples.len() as u64 <= taken - lost && samples.len() as u64 + 2 >= taken - lost);
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let config = PlantConfig::fifty_metre_model();
    let run = |seed| {
        let mut plant = common::plant(&config, seed);
        let mut samples = Vec::new();
        for _ in 0..3000 {
            plant.step(0.001);
            samples.extend(plant.take_tracker_sample());
        }
        (plant.cabin_true(), plant.feed_true(), samples)
    };
    let (a, fa, sa) = run(7);
    let (b, fb, sb) = run(7);
    let (c, _, sc) = run(8);
    assert_eq!(a, b, "bit-identical cabin");
    assert_eq!(fa, fb, "bit-identical feed");
    assert_eq!(sa, sb, "bit-identical tracker samples");
    assert_ne!(a, c, "the wind differs");
    assert_ne!(sa[10].pose, sc[10].pose, "the tracker's noise differs");
}
