use super::*;
use feedtrack_testkit::gauss::{SeededGaussian, std_dev};
use std::f64::consts::TAU;

const H: f64 = 1.0 / 330.0;
const NOISE: f64 = 1e-5;
const LEG: f64 = 0.737;

fn rms(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (sum / n as f64).sqrt()
}

fn params(h0_steps: f64) -> TdParams {
    TdParams::new(H, h0_steps * H, 25.0).unwrap()
}

/// Velocity noise (m/s) of a differentiator on a constant leg with tracker noise.
fn velocity_noise(p: TdParams, seed: u64) -> f64 {
    let mut td = Td::new(p);
    let mut noise = SeededGaussian::new(seed);
    let v: Vec<f64> = (0..30_000)
        .map(|_| td.update(LEG + NOISE * noise.sample()).unwrap().1)
        .skip(1_000)
        .collect();
    std_dev(&v)
}

fn backward_difference_noise(seed: u64) -> f64 {
    let mut noise = SeededGaussian::new(seed);
    let r: Vec<f64> = (0..30_000).map(|_| LEG + NOISE * noise.sample()).collect();
    let v: Vec<f64> = r.windows(2).map(|w| (w[1] - w[0]) / H).collect();
    std_dev(&v)
}

#[test]
fn fst_is_continuous_where_the_linear_zone_ends() {
    // The paper's printed y/2 makes `a`, hence fst, jump at |y| = d0 unless h0 = 2.
    for &(delta, h0) in &[(25.0, H), (25.0, 4.0 * H), (250.0, 10.0 * H), (1.0, 0.5)] {
        let d0 = h0 * h0 * delta;
        for &x2 in &[0.0, 0.1 * delta * h0, -0.3 * delta * h0] {
            for &side in &[1.0, -1.0] {
                let x1 = side * d0 - h0 * x2; // y exactly at the threshold
                let eps = 1e-9 * d0;
                let inside = fst(x1 - side * eps, x2, delta, h0);
                let outside = fst(x1 + side * eps, x2, delta, h0);
                assert!(
                    (inside - outside).abs() < 1e-5 * delta,
                    "{delta} {h0} {x2} {side}"
                );
            }
        }
    }
}

#[test]
fn fst_never_exceeds_the_acceleration_bound() {
    let mut g = SeededGaussian::new(3);
    for _ in 0..10_000 {
        let (x1, x2) = (g.sample() * 0.1, g.sample());
        assert!(fst(x1, x2, 25.0, 4.0 * H).abs() <= 25.0 * (1.0 + 1e-12));
    }
}

#[test]
fn with_h0_equal_to_h_it_is_a_dead_beat_difference() {
    // In the linear zone both poles are at zero: from any nearby state the differentiator
    // sits exactly on a constant input after two steps.
    let mut td = Td::with_state(params(1.0), LEG + 2e-4, -0.01);
    td.update(LEG).unwrap();
    let (x1, x2) = td.update(LEG).unwrap();
    assert!((x1 - LEG).abs() < 1e-15 && x2.abs() < 1e-12, "{x1} {x2}");

    // So it filters nothing: its velocity noise is that of a backward difference.
    let td_noise = velocity_noise(params(1.0), 5);
    let fd_noise = backward_difference_noise(5);
    assert!(
        (td_noise / fd_noise - 1.0).abs() < 0.03,
        "{td_noise} vs {fd_noise}"
    );
}

#[test]
fn velocity_noise_matches_the_design_figures() {
    // docs/CONTROL.md: 0.01 mm of noise at 330 Hz gives ≈4.7 mm/s for h0 = h,
    // ≈0.4 mm/s for 3h and ≈0.06 mm/s for 10h.
    for &(k, lo, hi) in &[
        (1.0, 4.4e-3, 5.0e-3),
        (3.0, 0.37e-3, 0.45e-3),
        (10.0, 0.05e-3, 0.07e-3),
    ] {
        let n = velocity_noise(params(k), 17);
        eprintln!("h0 = {k}h: velocity noise {:.3} mm/s", n * 1e3);
        assert!((lo..hi).contains(&n), "h0 = {k}h: {n}");
    }
}

#[test]
fn tracks_a_noisy_sway_with_bounded_lag_and_less_noise_than_a_difference() {
    let (amp, w) = (0.02, TAU * 0.1);
    let mut td = SerialTd::cabin_leg();
    let mut g = SeededGaussian::new(23);
    let n = 20_000;
    let mut r = Vec::with_capacity(n);
    let mut est = Vec::with_capacity(n);
    for i in 0..n {
        let s = LEG + amp * (w * i as f64 * H).sin() + NOISE * g.sample();
        r.push(s);
        est.push(td.update(s).unwrap());
    }
    let truth_v = |t: f64| amp * w * (w * t).cos();
    let truth_a = |t: f64| -amp * w * w * (w * t).sin();
    let settled = 1_000..n;

    // The lag that best explains the velocity estimate, against the analytic derivative.
    let fit = |lag: f64| {
        rms(settled
            .clone()
            .map(|i| est[i].velocity - truth_v((i + 1) as f64 * H - lag)))
    };
    let (lag, resid) = (0..100)
        .map(|k| (k as f64 * 0.5e-3, fit(k as f64 * 0.5e-3)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let h0 = TdParams::cabin_leg().h0();
    assert!(lag <= 2.0 * h0, "velocity lag {lag} s");
    let fd = rms(settled
        .clone()
        .map(|i| (r[i] - r[i - 1]) / H - truth_v((i as f64 - 0.5) * H)));
    assert!(resid < fd / 10.0, "TD {resid} m/s, difference {fd} m/s");

    // Without any lag allowance the error is still far below the difference's.
    assert!(fit(0.0) < fd / 5.0);

    // Acceleration follows too, within the noise figure plus the lag.
    let acc = rms(settled
        .clone()
        .map(|i| est[i].acceleration - truth_a((i + 1) as f64 * H)));
    assert!(acc < 0.02, "acceleration error {acc} m/s²");
}

#[test]
fn first_sample_start_has_no_transient_unlike_the_zero_start() {
    let (amp, w) = (0.02, TAU * 0.05);
    let signal = |i: usize| LEG + amp * (w * i as f64 * H).sin();
    let run = |mut td: Td| {
        let mut worst = (0.0f64, 0.0f64);
        for i in 0..660 {
            let (x1, x2) = td.update(signal(i)).unwrap();
            worst = (worst.0.max((x1 - signal(i)).abs()), worst.1.max(x2.abs()));
        }
        worst
    };
    let (ours_err, ours_v) = run(Td::new(TdParams::cabin_leg()));
    let (zero_err, zero_v) = run(Td::with_state(TdParams::cabin_leg(), 0.0, 0.0));
    // Ours: only the steady lag of a slow sinusoid, under 0.2 mm; no velocity spike.
    assert!(ours_err < 2e-4, "{ours_err}");
    assert!(ours_v < 1.2 * amp * w, "{ours_v}");
    // The paper's zero start: the whole leg length as error and metres per second.
    assert!(zero_err > 0.7 && zero_v > 1.0, "{zero_err} {zero_v}");
}

#[test]
fn step_is_reached_in_near_minimum_time_without_overshoot() {
    for &(step, delta) in &[(0.01, 25.0), (0.1, 25.0), (0.002, 2.5)] {
        let p = TdParams::new(H, 4.0 * H, delta).unwrap();
        let mut td = Td::with_state(p, 0.0, 0.0);
        // Bang-bang with |acceleration| ≤ δ cannot cover `step` from rest to rest faster.
        let t_min = 2.0 * (step / delta).sqrt();
        let (mut reached, mut peak, mut prev_v) = (None, 0.0f64, 0.0);
        for i in 1..=2_000 {
            let (x1, x2) = td.update(step).unwrap();
            assert!(
                (x2 - prev_v).abs() <= delta * H * (1.0 + 1e-9),
                "acceleration bound"
            );
            prev_v = x2;
            peak = peak.max(x1);
            if reached.is_none() && (x1 - step).abs() <= 0.01 * step {
                reached = Some(i as f64 * H);
            }
        }
        let t = reached.expect("step never reached");
        assert!(
            t >= t_min - 2.0 * H,
            "{step}: {t} s beats the bound {t_min} s"
        );
        assert!(t <= t_min + 10.0 * p.h0(), "{step}: {t} s, bound {t_min} s");
        assert!(peak <= step * 1.005, "{step}: overshoot to {peak}");
    }
}

#[test]
fn parameters_and_samples_are_validated() {
    assert_eq!(TdParams::new(0.0, 0.1, 1.0), Err(TdError::Step(0.0)));
    assert!(matches!(
        TdParams::new(f64::NAN, 0.1, 1.0),
        Err(TdError::Step(_))
    ));
    assert!(matches!(
        TdParams::new(H, 0.5 * H, 1.0),
        Err(TdError::FilterFactor { .. })
    ));
    assert!(matches!(
        TdParams::new(H, f64::INFINITY, 1.0),
        Err(TdError::FilterFactor { .. })
    ));
    assert_eq!(TdParams::new(H, H, -1.0), Err(TdError::SpeedFactor(-1.0)));
    assert!(matches!(
        TdParams::new(H, H, f64::NAN),
        Err(TdError::SpeedFactor(_))
    ));
    let other = TdParams::new(2.0 * H, 2.0 * H, 1.0).unwrap();
    assert!(matches!(
        SerialTd::new(params(1.0), other),
        Err(TdError::StepMismatch(..))
    ));

    let mut td = SerialTd::cabin_leg();
    td.update(LEG).unwrap();
    td.update(LEG + 1e-4).unwrap();
    let before = td;
    assert!(matches!(td.update(f64::NAN), Err(TdError::Input(_))));
    assert_eq!(td, before);
    td.reset();
    assert!(!td.first().is_started());
    assert_eq!(
        td.update(LEG).unwrap(),
        Derivatives {
            value: LEG,
            ..Default::default()
        }
    );
}
