use super::*;
use proptest::prelude::*;
use std::f64::consts::TAU;

const DT: f64 = 1e-3;
const HOME: f64 = 0.737;

/// A leg servo that lags its command: the command reaches it `delay` ticks late, and it
/// follows as a second-order system (natural frequency `wn` rad/s, damping `zeta`),
/// integrated with 10 sub-steps per tick.
struct LaggingLeg {
    wn: f64,
    zeta: f64,
    queue: [f64; 8],
    delay: usize,
    x: f64,
    v: f64,
}

impl LaggingLeg {
    fn new(x: f64, wn: f64, zeta: f64, delay: usize) -> Self {
        Self {
            wn,
            zeta,
            queue: [x; 8],
            delay,
            x,
            v: 0.0,
        }
    }

    fn tick(&mut self, command: f64) -> f64 {
        self.queue.rotate_right(1);
        self.queue[0] = command;
        let u = self.queue[self.delay];
        let h = DT / 10.0;
        for _ in 0..10 {
            self.v += h * (self.wn * self.wn * (u - self.x) - 2.0 * self.zeta * self.wn * self.v);
            self.x += h * self.v;
        }
        self.x
    }
}

/// The plan: a 5 mm/s ramp plus a 10 mm, 0.2 Hz sway, different per leg.
fn plan(leg: usize, t: f64) -> f64 {
    let phase = leg as f64;
    HOME + 0.005 * t + 0.01 * ((TAU * 0.2 * t + phase).sin() - phase.sin())
}

fn plan_legs(t: f64) -> Legs {
    Legs::from_fn(|i, _| plan(i, t))
}

/// RMS joint-space tracking error (m) over the last 10 s of a 20 s run, and the largest
/// correction (m) seen.
fn run(cfg: AipidConfig) -> (f64, f64, Supervisor) {
    let mut sup = Supervisor::new(cfg).unwrap();
    let mut legs: Vec<LaggingLeg> = (0..6)
        .map(|i| LaggingLeg::new(plan(i, 0.0), TAU * (6.0 + i as f64), 0.7, 1 + i % 3))
        .collect();
    let mut measured = plan_legs(0.0);
    let (mut sq, mut count, mut worst) = (0.0, 0, 0.0f64);
    for k in 0..20_000 {
        let t = k as f64 * DT;
        let (now, next) = (plan_legs(t), plan_legs(t + DT));
        let cmd = sup.update(&now, &measured, &next, DT).unwrap();
        worst = worst.max((cmd - next).amax());
        for i in 0..6 {
            measured[i] = legs[i].tick(cmd[i]);
        }
        if k >= 10_000 {
            sq += (plan_legs(t + DT) - measured).norm_squared();
            count += 6;
        }
    }
    ((sq / count as f64).sqrt(), worst, sup)
}

#[test]
fn supervisor_reduces_the_tracking_error_of_lagging_legs() {
    let on = AipidConfig::default();
    let off = AipidConfig {
        enabled: false,
        ..on
    };
    let fixed = AipidConfig { gamma: 0.0, ..on };
    let (rms_on, worst, sup) = run(on);
    let (rms_off, none, _) = run(off);
    let (rms_fixed, _, _) = run(fixed);
    eprintln!(
        "RMS error: off {:.3} mm, fixed PID {:.3} mm, AIPID {:.3} mm (factor {:.1}); gains {:?}",
        rms_off * 1e3,
        rms_fixed * 1e3,
        rms_on * 1e3,
        rms_off / rms_on,
        sup.gains()[0]
    );
    assert!(rms_on < rms_off / 4.0, "on {rms_on}, off {rms_off}");
    assert!(
        rms_on <= rms_fixed * 1.01,
        "adaptation must not hurt: {rms_on} vs {rms_fixed}"
    );
    assert_eq!(none, 0.0);
    assert!(worst <= on.max_correction);
}

#[test]
fn off_returns_the_plan_exactly_and_freezes_the_gains() {
    let cfg = AipidConfig {
        enabled: false,
        ..AipidConfig::default()
    };
    let mut sup = Supervisor::new(cfg).unwrap();
    let g0 = sup.gains();
    for k in 0..1_000 {
        let t = k as f64 * DT;
        let measured = plan_legs(t) + Legs::repeat(1e-3 * (k as f64).sin());
        let next = plan_legs(t + DT);
        assert_eq!(
            sup.update(&plan_legs(t), &measured, &next, DT).unwrap(),
            next
        );
    }
    assert_eq!(sup.gains(), g0);

    // Switching on and off again keeps the adapted gains frozen while off.
    sup.set_enabled(true);
    for k in 0..100 {
        let t = k as f64 * DT;
        sup.update(
            &plan_legs(t),
            &(plan_legs(t) - Legs::repeat(1e-3)),
            &plan_legs(t + DT),
            DT,
        )
        .unwrap();
    }
    let adapted = sup.gains();
    assert_ne!(adapted, g0);
    sup.set_enabled(false);
    sup.update(&plan_legs(0.0), &plan_legs(0.1), &plan_legs(0.2), DT)
        .unwrap();
    assert_eq!(sup.gains(), adapted);
}

#[test]
fn fixed_gains_at_the_top_of_their_clamps_are_still_stable() {
    // Adaptation can take the gains anywhere in their ranges: the corner must not ring up.
    let d = AipidConfig::default();
    let cfg = AipidConfig {
        gamma: 0.0,
        leakage: 0.0,
        initial: [d.max; 6],
        ..d
    };
    let (rms, _, _) = run(cfg);
    let (rms_off, _, _) = run(AipidConfig {
        enabled: false,
        ..d
    });
    assert!(rms < rms_off, "{rms} vs {rms_off}");
}

#[test]
fn configuration_and_inputs_are_validated() {
    let d = AipidConfig::default();
    let bad = |cfg: AipidConfig| Supervisor::new(cfg).err();
    assert_eq!(
        bad(AipidConfig {
            gamma: f64::NAN,
            ..d
        }),
        Some(AipidError::NonFinite)
    );
    assert_eq!(
        bad(AipidConfig { gamma: -1.0, ..d }),
        Some(AipidError::Negative)
    );
    assert_eq!(
        bad(AipidConfig {
            time_scale: 0.0,
            ..d
        }),
        Some(AipidError::Negative)
    );
    assert_eq!(
        bad(AipidConfig { epsilon: 0.0, ..d }),
        Some(AipidError::Negative)
    );
    assert_eq!(
        bad(AipidConfig {
            max_correction: -1e-3,
            ..d
        }),
        Some(AipidError::Negative)
    );
    let max = Gains { ki: -1.0, ..d.max };
    assert_eq!(
        bad(AipidConfig { max, ..d }),
        Some(AipidError::GainRange { leg: 0, gain: "ki" })
    );
    let mut initial = d.initial;
    initial[4].kd = 1.0;
    assert_eq!(
        bad(AipidConfig { initial, ..d }),
        Some(AipidError::GainRange { leg: 4, gain: "kd" })
    );

    let mut sup = Supervisor::new(d).unwrap();
    let l = plan_legs(0.0);
    assert_eq!(sup.update(&l, &l, &l, 0.0), Err(AipidError::Period(0.0)));
    let mut nan = l;
    nan[3] = f64::NAN;
    let before = sup;
    assert_eq!(
        sup.update(&l, &nan, &l, DT),
        Err(AipidError::Input { leg: 3 })
    );
    assert_eq!(sup, before);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn gains_stay_in_their_clamps_and_corrections_in_their_limit(
        gamma in 0.0..1e3f64,
        leakage in 0.0..10.0f64,
        dt in 1e-4..1e-2f64,
        inputs in prop::collection::vec((-0.1..0.1f64, -0.1..0.1f64, -0.1..0.1f64), 1..300),
    ) {
        let cfg = AipidConfig { gamma, leakage, ..AipidConfig::default() };
        let mut sup = Supervisor::new(cfg).unwrap();
        for (now, meas, next) in inputs {
            let (now, meas, next) = (Legs::repeat(HOME + now), Legs::repeat(HOME + meas), Legs::repeat(HOME + next));
            let cmd = sup.update(&now, &meas, &next, dt).unwrap();
            prop_assert!((cmd - next).amax() <= cfg.max_correction * (1.0 + 1e-12));
            for g in sup.gains() {
                prop_assert!((cfg.min.kp..=cfg.max.kp).contains(&g.kp));
                prop_assert!((cfg.min.ki..=cfg.max.ki).contains(&g.ki));
                prop_assert!((cfg.min.kd..=cfg.max.kd).contains(&g.kd));
            }
        }
    }
}

#[test]
fn each_leg_starts_at_its_own_initial_gains() {
    let mut cfg = AipidConfig::default();
    for (i, g) in cfg.initial.iter_mut().enumerate() {
        g.kp = 0.1 * (i + 1) as f64;
    }
    let sup = Supervisor::new(cfg).unwrap();
    for (i, g) in sup.gains().iter().enumerate() {
        assert_eq!(g.kp, 0.1 * (i + 1) as f64);
    }
}

#[test]
fn set_config_keeps_the_adaptation_and_clamps_it_into_the_new_limits() {
    let (_, _, mut adapted) = run(AipidConfig::default());
    let before = adapted.gains();
    let integrals: Vec<f64> = adapted.legs.iter().map(Aipid::integral).collect();
    assert!(
        before
            .iter()
            .any(|g| g.kp != AipidConfig::default().initial[0].kp),
        "the run adapts the gains"
    );
    assert!(integrals.iter().any(|&i| i != 0.0));

    // Wider limits and another γ: nothing restarts.
    let d = AipidConfig::default();
    let wider = AipidConfig {
        gamma: 0.1,
        max: Gains { kp: 2.0, ..d.max },
        ..d
    };
    let mut same = adapted;
    same.set_config(wider).unwrap();
    assert_eq!(same.gains(), before);
    assert_eq!(*same.config(), wider);
    for (leg, i) in integrals.iter().enumerate() {
        assert_eq!(same.legs[leg].integral(), *i);
        assert_eq!(same.legs[leg].last_error, adapted.legs[leg].last_error);
    }

    // Narrower ones clamp the adapted gains and the integral.
    let mut narrow = AipidConfig::default();
    let top = before.iter().map(|g| g.kp).fold(f64::INFINITY, f64::min) * 0.5;
    narrow.max.kp = top.max(narrow.min.kp);
    narrow.set_initial_all(Gains {
        kp: narrow.max.kp,
        ..narrow.initial[0]
    });
    narrow.integral_limit = 1e-9;
    adapted.set_config(narrow).unwrap();
    for (leg, g) in adapted.gains().iter().enumerate() {
        assert!(g.kp <= narrow.max.kp, "leg {leg}: {g:?}");
        assert_eq!(g.ki, before[leg].ki);
        assert!(adapted.legs[leg].integral().abs() <= 1e-9);
    }

    // A refused configuration changes nothing.
    let keep = adapted;
    let bad = AipidConfig {
        gamma: f64::NAN,
        ..AipidConfig::default()
    };
    assert_eq!(adapted.set_config(bad), Err(AipidError::NonFinite));
    assert_eq!(adapted, keep);
}
