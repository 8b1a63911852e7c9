use super::*;
use proptest::prelude::*;

const DT: f64 = 1e-3;
const MID: f64 = 0.737;

fn cfg() -> LimitsConfig {
    LimitsConfig::paper_actuator(MID).unwrap()
}

fn legs(v: f64) -> Legs {
    Legs::repeat(v)
}

/// Checks one shaped tick against the limits, from the previous command and velocity.
fn check_limits(c: &LimitsConfig, prev: &Legs, prev_v: &Legs, out: &Shaped) {
    let eps = 1e-9;
    for i in 0..6 {
        let (p, v) = (out.command[i], out.velocity[i]);
        assert!(
            p >= c.min_length() - eps && p <= c.max_length() + eps,
            "leg {i} at {p}"
        );
        assert!(
            ((p - prev[i]) / DT - v).abs() < 1e-6,
            "velocity is the command's own"
        );
        assert!(
            v.abs() <= c.max_velocity() * (1.0 + eps),
            "leg {i} at {v} m/s"
        );
        let a = (v - prev_v[i]) / DT;
        assert!(
            a.abs() <= c.max_acceleration() * (1.0 + 1e-6),
            "leg {i} at {a} m/s²"
        );
    }
}

#[test]
fn configuration_is_validated() {
    assert_eq!(
        LimitsConfig::new(0.8, 0.6, 0.3, 7.7, 0.0),
        Err(LimitsError::Stroke { min: 0.8, max: 0.6 })
    );
    assert_eq!(
        LimitsConfig::new(0.6, 0.8, 0.0, 7.7, 0.0),
        Err(LimitsError::Bound)
    );
    assert_eq!(
        LimitsConfig::new(0.6, 0.8, 0.3, -1.0, 0.0),
        Err(LimitsError::Bound)
    );
    assert_eq!(
        LimitsConfig::new(0.6, 0.8, 0.3, 7.7, -0.1),
        Err(LimitsError::Bound)
    );
    assert_eq!(
        LimitsConfig::new(0.6, f64::NAN, 0.3, 7.7, 0.0),
        Err(LimitsError::NonFinite)
    );
    let mut s = Shaper::new(cfg(), &legs(MID));
    assert_eq!(s.shape(&legs(MID), 0.0), Err(LimitsError::Period(0.0)));
    let mut t = legs(MID);
    t[2] = f64::NAN;
    assert_eq!(
        s.shape(&t, DT),
        Err(LimitsError::NonFiniteTarget { leg: 2 })
    );
}

#[test]
fn slow_reachable_target_passes_unchanged() {
    // A 5 mm/s ramp plus a 1 mm, 0.5 Hz sine: well inside every limit.
    let mut s = Shaper::new(cfg(), &legs(MID));
    for k in 1..5_000 {
        let t = k as f64 * DT;
        let mut target = legs(MID);
        for i in 0..6 {
            // Starts at rest but for the ramp's 5 mm/s, a 5 m/s² first tick.
            let sway = 1.0 - (std::f64::consts::TAU * 0.5 * t).cos();
            target[i] += 0.005 * t + (1e-3 - 1e-4 * i as f64) * sway;
        }
        let out = s.shape(&target, DT).unwrap();
        assert_eq!(out.command, target, "tick {k}");
        assert!(!out.any_limited(), "tick {k}: {:?}", out.flags);
    }
}

#[test]
fn step_is_approached_without_overshoot_in_near_minimum_time() {
    let c = cfg();
    for &step in &[0.1, -0.1, 1e-3, -2e-4, 0.02] {
        let mut s = Shaper::new(c, &legs(MID));
        let target = legs(MID + step);
        let (mut prev, mut prev_v) = (legs(MID), Legs::zeros());
        let mut arrived = None;
        for k in 1..2_000 {
            let out = s.shape(&target, DT).unwrap();
            check_limits(&c, &prev, &prev_v, &out);
            let moved = (out.command[0] - MID) * step.signum();
            assert!(
                moved <= step.abs() + 1e-12,
                "step {step}: overshoot to {moved}"
            );
            assert!(
                moved + 1e-12 >= (prev[0] - MID) * step.signum(),
                "step {step}: went back"
            );
            if arrived.is_none() && out.command == target {
                arrived = Some(k as f64 * DT);
                assert!(
                    out.velocity.amax() <= c.max_acceleration() * DT,
                    "arrives able to stop"
                );
            }
            if arrived.is_none() {
                assert!(out.any_limited());
            }
            (prev, prev_v) = (out.command, out.velocity);
        }
        // Rest to rest under |v| ≤ 0.305 m/s and |a| ≤ 7.7 m/s²: a bang-bang profile.
        let (d, v, a) = (step.abs(), c.max_velocity(), c.max_acceleration());
        let t_min = if d > v * v / a {
            d / v + v / a
        } else {
            2.0 * (d / a).sqrt()
        };
        let t = arrived.expect("never arrived");
        assert!(
            t >= t_min - 2.0 * DT && t <= 1.05 * t_min + 5.0 * DT,
            "step {step}: {t} s vs {t_min} s"
        );
        let out = s.shape(&target, DT).unwrap();
        assert!(!out.any_limited() && out.command == target, "stays put");
    }
}

#[test]
fn moving_target_is_caught_up_and_then_followed_exactly() {
    let c = cfg();
    let mut s = Shaper::new(c, &legs(MID));
    let mut last = None;
    for k in 1..1_000 {
        let target = legs(MID - 0.05 + 0.1 * k as f64 * DT);
        let out = s.shape(&target, DT).unwrap();
        if !out.any_limited() {
            last.get_or_insert(k);
            assert_eq!(out.command, target);
        } else {
            assert!(last.is_none(), "lost the target again at tick {k}");
        }
    }
    assert!(last.expect("never caught up") < 500);
}

#[test]
fn target_beyond_the_margin_is_a_fault_and_keeps_the_state() {
    let c = cfg();
    let mut s = Shaper::new(c, &legs(MID));
    s.shape(&legs(MID + 0.001), DT).unwrap();
    let before = s;
    let mut t = legs(MID);
    t[4] = c.max_length() + c.fault_margin() + 1e-4;
    assert_eq!(
        s.shape(&t, DT),
        Err(LimitsError::BeyondStroke {
            leg: 4,
            target: t[4]
        })
    );
    assert_eq!(s, before);
    t[4] = c.min_length() - c.fault_margin() - 1e-4;
    assert!(matches!(
        s.shape(&t, DT),
        Err(LimitsError::BeyondStroke { leg: 4, .. })
    ));

    // Within the margin it is clamped to the stroke and flagged.
    t[4] = c.max_length() + 0.5 * c.fault_margin();
    let mut s = Shaper::new(c, &legs(c.max_length() - 1e-4));
    let mut out = s.shape(&t, DT).unwrap();
    assert!(out.flags[4].contains(LimitFlags::STROKE));
    for _ in 0..100 {
        out = s.shape(&t, DT).unwrap();
    }
    assert_eq!(out.command[4], c.max_length());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_targets_never_break_a_limit(
        start in -0.12..0.12f64,
        targets in prop::collection::vec((-0.131..0.131f64, 0usize..40), 1..12),
    ) {
        let c = cfg();
        let mut s = Shaper::new(c, &legs(MID + start));
        let (mut prev, mut prev_v) = (legs(MID + start), Legs::zeros());
        for (offset, hold) in targets {
            // Each leg gets a differently scaled copy, so the legs disagree.
            let mut target = legs(MID);
            for i in 0..6 {
                target[i] += offset * (1.0 - 0.15 * i as f64);
            }
            for _ in 0..hold * 10 {
                let out = s.shape(&target, DT).unwrap();
                check_limits(&c, &prev, &prev_v, &out);
                (prev, prev_v) = (out.command, out.velocity);
            }
        }
    }
}
