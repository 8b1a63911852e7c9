use super::*;
use crate::Legs;
use crate::limits::{LimitsConfig, Shaper};
use std::f64::consts::TAU;

const SUBSTEPS: usize = 20;

/// A leg as a mass with viscous friction and a constant load, integrated with a step
/// of 1/20 servo period while the thrust is held (what a DAC does).
#[derive(Clone, Copy)]
struct Leg {
    mass: f64,
    friction: f64,
    load: f64,
    x: f64,
    v: f64,
}

impl Leg {
    fn new(x: f64) -> Self {
        Self {
            mass: ASSUMED_MASS,
            friction: ASSUMED_FRICTION,
            load: 0.0,
            x,
            v: 0.0,
        }
    }

    fn advance(&mut self, thrust: f64, period: f64) {
        let h = period / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            self.v += h * (thrust - self.friction * self.v - self.load) / self.mass;
            self.x += h * self.v;
        }
    }
}

/// Runs a servo on a leg along a reference (position m, velocity m/s, acceleration m/s²)
/// and returns the positions after each sample and the largest thrust seen.
fn run(
    gains: ServoGains,
    mut leg: Leg,
    samples: usize,
    reference: impl Fn(f64) -> (f64, f64, f64),
) -> (Vec<f64>, f64) {
    let scaling = ServoScaling::default();
    let mut servo = ExecutiveServo::new(gains, scaling);
    let mut xs = Vec::with_capacity(samples);
    let mut peak = 0.0f64;
    for k in 0..samples {
        let (p, v, a) = reference(k as f64 * scaling.period);
        let f = servo.update(p, v, a, leg.x);
        peak = peak.max(f.abs());
        leg.advance(f, scaling.period);
        xs.push(leg.x);
    }
    (xs, peak)
}

/// Overshoot (fraction of the step) and the time (s) after which the response stays within
/// 2 % of the step.
fn step_metrics(xs: &[f64], step: f64) -> (f64, f64) {
    let period = ServoScaling::default().period;
    let overshoot = xs.iter().map(|x| x / step - 1.0).fold(f64::MIN, f64::max);
    let last_out = xs.iter().rposition(|x| (x / step - 1.0).abs() > 0.02);
    (overshoot, last_out.map_or(0.0, |i| (i + 1) as f64 * period))
}

#[test]
fn table_i_step_responses_are_stable_and_settle() {
    let scaling = ServoScaling::default();
    let step = 1e-5; // small enough to stay off the thrust limit
    let before = 10; // the servo runs at rest first, so it sees the step as one
    for leg in 0..6 {
        let gains = ServoGains::table_i(leg, &scaling);
        let (xs, _) = run(gains, Leg::new(0.0), 2_000, |t| {
            (
                if t < before as f64 * scaling.period {
                    0.0
                } else {
                    step
                },
                0.0,
                0.0,
            )
        });
        let (overshoot, settle) = step_metrics(&xs[before..], step);
        eprintln!(
            "leg {}: overshoot {:.0} %, 2 % settling {:.1} ms",
            leg + 1,
            overshoot * 100.0,
            settle * 1e3
        );
        assert!(overshoot < 0.5, "leg {}: overshoot {overshoot}", leg + 1);
        assert!(settle < 0.012, "leg {}: settles in {settle} s", leg + 1);
        assert!(
            xs[1_500..].iter().all(|x| (x / step - 1.0).abs() < 1e-3),
            "leg {} at rest",
            leg + 1
        );
    }
}

#[test]
fn integrator_carries_a_constant_load() {
    let scaling = ServoScaling::default();
    let mut leg = Leg::new(0.0);
    leg.load = 100.0; // N, about a leg's share of the platform's weight
    let (xs, _) = run(ServoGains::table_i(3, &scaling), leg, 4_000, |_| {
        (0.0, 0.0, 0.0)
    });
    let sag = xs.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(sag > 1e-6, "the load must show at first: {sag}");
    assert!(
        xs[3_000..].iter().all(|x| x.abs() < 0.02 * sag),
        "left {}",
        xs[3_999]
    );
}

#[test]
fn shaped_step_with_feed_forward_does_not_overshoot() {
    // The drive never sees a bare step: the shaper makes a bang-bang move first.
    let scaling = ServoScaling::default();
    let cfg = LimitsConfig::paper_actuator(0.0).unwrap();
    let step = 0.005;
    let n = 400;
    let mut shaper = Shaper::new(cfg, &Legs::zeros());
    let (mut plan, mut last_v) = (Vec::with_capacity(n), 0.0);
    for _ in 0..n {
        let out = shaper.shape(&Legs::repeat(step), scaling.period).unwrap();
        let v = out.velocity[0];
        plan.push((out.command[0], v, (v - last_v) / scaling.period));
        last_v = v;
    }
    for leg in 0..6 {
        let gains = ServoGains::table_i(leg, &scaling);
        let (xs, peak) = run(gains, Leg::new(0.0), 2 * n, |t| {
            plan[((t / scaling.period).round() as usize).min(n - 1)]
        });
        let (overshoot, settle) = step_metrics(&xs, step);
        assert!(overshoot < 0.005, "leg {}: overshoot {overshoot}", leg + 1);
        assert!(settle < 0.05, "leg {}: settles in {settle} s", leg + 1);
        assert!(peak <= scaling.max_thrust());
    }
}

/// Largest tracking error (m) along a reference, from a leg already moving with it (but a
/// servo with an empty integrator), on a leg that may differ from the assumed one.
fn tracking_error(gains: ServoGains, leg: Leg, reference: impl Fn(f64) -> (f64, f64, f64)) -> f64 {
    let period = ServoScaling::default().period;
    let n = 8_000;
    let (xs, _) = run(gains, leg, n, &reference);
    (0..n)
        .map(|k| (xs[k] - reference((k + 1) as f64 * period).0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn feed_forward_tracks_ramp_and_sine_better_than_feedback_alone() {
    let scaling = ServoScaling::default();
    let ramp = |t: f64| (0.005 * t, 0.005, 0.0);
    let w = TAU * 0.5;
    let sine = |t: f64| {
        (
            1e-3 * (w * t).sin(),
            1e-3 * w * (w * t).cos(),
            -1e-3 * w * w * (w * t).sin(),
        )
    };
    let mut off_model = Leg::new(0.0);
    (off_model.mass, off_model.friction) = (120.0, 600.0);
    for leg in 0..6 {
        let ff = ServoGains::table_i(leg, &scaling);
        let fb = ff.without_feed_forward();
        for (name, reference) in [("ramp", &ramp as &dyn Fn(f64) -> _), ("sine", &sine)] {
            let (x0, v0, _) = reference(0.0);
            let start = Leg {
                v: v0,
                ..Leg::new(x0)
            };
            let (with, without) = (
                tracking_error(ff, start, reference),
                tracking_error(fb, start, reference),
            );
            let mut mismatched = off_model;
            (mismatched.x, mismatched.v) = (x0, v0);
            let rough = tracking_error(ff, mismatched, reference);
            eprintln!(
                "leg {} {name}: error {:.3} µm with feed-forward ({:.3} µm on a 120 kg leg), {:.3} µm without",
                leg + 1,
                with * 1e6,
                rough * 1e6,
                without * 1e6
            );
            assert!(with < 0.2e-6, "leg {} {name}: {with}", leg + 1);
            assert!(
                rough < without / 2.0,
                "leg {} {name}: {rough} vs {without}",
                leg + 1
            );
            assert!(with < without / 10.0);
        }
    }
}

#[test]
fn thrust_never_exceeds_the_limit_and_a_large_step_still_settles() {
    let scaling = ServoScaling::default();
    for leg in 0..6 {
        let step = 0.05;
        let (xs, peak) = run(
            ServoGains::table_i(leg, &scaling),
            Leg::new(0.0),
            4_000,
            |_| (step, 0.0, 0.0),
        );
        assert!(peak <= scaling.max_thrust() * (1.0 + 1e-12), "{peak} N");
        assert!(
            (peak - scaling.max_thrust()).abs() < 1e-9,
            "a 50 mm step saturates"
        );
        assert!(
            xs[3_000..].iter().all(|x| (x / step - 1.0).abs() < 0.01),
            "leg {} settles",
            leg + 1
        );
    }
    let mut servo = ExecutiveServo::new(ServoGains::table_i(0, &scaling), scaling);
    for _ in 0..10_000 {
        servo.update(1.0, 0.0, 0.0, 0.0);
    }
    assert!(
        servo.integral_thrust().abs()
            <= scaling.integrator_limit * scaling.newtons_per_dac * (1.0 + 1e-12)
    );
    servo.reset();
    assert_eq!(servo.integral_thrust(), 0.0);
}
