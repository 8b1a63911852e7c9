//! The cabin predictors on a noisy, swaying cabin: the paper's tracking-differentiator
//! predictor against its own baseline (per-axis finite differences) and against no
//! prediction, on the same seeded signal.

mod common;

use common::{Noise, measure, swaying_cabin};
use feedtrack_control::Pose;
use feedtrack_control::predictor::{
    CabinPredictor, KalmanPredictorConfig, PaperPredictorConfig, Predictor, PredictorKind,
};
use feedtrack_control::trajectory::Track;
use nalgebra::{Point3, Vector3};

/// RMS error (m) of the predicted feed point (0.63 m under the cabin, where rotation
/// errors show) over a run of 60 s of 330 Hz samples, predicting 3 ms ahead of each
/// sample (one 1 kHz control period plus two of latency).
fn rms_feed_point_error(kind: PredictorKind, seed: u64) -> f64 {
    let track = Track::paper();
    let mut predictor = CabinPredictor::new(
        kind,
        &PaperPredictorConfig::default(),
        &KalmanPredictorConfig::default(),
    );
    let mut noise = Noise(seed);
    let feed_point = Point3::new(0.0, 0.0, -0.63);
    let horizon = 0.003;
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..(60 * 330) {
        let t = 100.0 + k as f64 / 330.0;
        let truth = swaying_cabin(&track, t, Vector3::zeros());
        let measured = measure(&truth, &mut noise);
        predictor.update(t, &measured).unwrap();
        let predicted = predictor.predict(t + horizon).unwrap();
        // Skip the first two seconds: every predictor starts from one sample.
        if k >= 660 {
            let future = swaying_cabin(&track, t + horizon, Vector3::zeros());
            sum += (predicted * feed_point - future * feed_point).norm_squared();
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn paper_predictor_beats_finite_differences_and_no_prediction() {
    for seed in [1, 2, 3] {
        let paper = rms_feed_point_error(PredictorKind::Paper, seed);
        let fd = rms_feed_point_error(PredictorKind::FiniteDifference, seed);
        let hold = rms_feed_point_error(PredictorKind::None, seed);
        let kalman = rms_feed_point_error(PredictorKind::Kalman, seed);
        println!(
            "seed {seed}: RMS feed-point prediction error, paper {:.1} µm, finite-difference {:.1} µm, none {:.1} µm, kalman {:.1} µm",
            paper * 1e6,
            fd * 1e6,
            hold * 1e6,
            kalman * 1e6
        );
        assert!(
            paper < 0.5 * fd,
            "paper {paper:e} vs finite-difference {fd:e}"
        );
        assert!(paper < hold, "paper {paper:e} vs none {hold:e}");
        // The rival filters the length too, where Eq. 4 keeps the raw measurement.
        assert!(kalman < 0.7 * paper, "kalman {kalman:e} vs paper {paper:e}");
    }
}

#[test]
fn a_noise_free_constant_velocity_cabin_is_predicted_exactly_enough() {
    // No noise, no sway: the track alone. Every predictor but "none" should land within
    // a micrometre at 3 ms; this pins the horizon arithmetic and the FK round trip.
    let track = Track::paper();
    let home = Pose::translation(0.0, 0.0, -0.63);
    for kind in [
        PredictorKind::Paper,
        PredictorKind::FiniteDifference,
        PredictorKind::Kalman,
    ] {
        let mut p = CabinPredictor::new(
            kind,
            &PaperPredictorConfig::default(),
            &KalmanPredictorConfig::default(),
        );
        let mut worst: f64 = 0.0;
        for k in 0..3300 {
            let t = k as f64 / 330.0;
            p.update(t, &track.nominal_cabin_pose_at(t, &home)).unwrap();
            let predicted = p.predict(t + 0.003).unwrap();
            if k > 330 {
                let truth = track.nominal_cabin_pose_at(t + 0.003, &home);
                worst = worst.max((predicted.translation.vector - truth.translation.vector).norm());
            }
        }
        assert!(worst < 1e-6, "{}: worst {worst:e} m", kind.name());
    }
}

#[test]
fn dropped_samples_are_bridged_and_out_of_order_ones_refused() {
    let track = Track::paper();
    let home = Pose::translation(0.0, 0.0, -0.63);
    let mut p = CabinPredictor::new(
        PredictorKind::Paper,
        &PaperPredictorConfig::default(),
        &KalmanPredictorConfig::default(),
    );
    assert!(p.predict(0.0).is_err(), "no measurement yet");
    for k in 0..1000 {
        // Every fifth sample lost.
        if k % 5 == 3 {
            continue;
        }
        let t = k as f64 / 330.0;
        p.update(t, &track.nominal_cabin_pose_at(t, &home)).unwrap();
    }
    let t_last = 999.0 / 330.0;
    let predicted = p.predict(t_last + 0.003).unwrap();
    let truth = track.nominal_cabin_pose_at(t_last + 0.003, &home);
    assert!((predicted.translation.vector - truth.translation.vector).norm() < 1e-6);
    assert!(
        p.update(t_last, &truth).is_err(),
        "a repeated timestamp is refused"
    );
    let nan = Pose::translation(f64::NAN, 0.0, 0.0);
    assert!(
        p.update(t_last + 1.0, &nan).is_err(),
        "a NaN pose is refused"
    );
    assert_eq!(
        p.last_sample_time(),
        Some(t_last),
        "a refused sample changes nothing"
    );
}

#[test]
fn predictor_names_round_trip() {
    for kind in [
        PredictorKind::Paper,
        PredictorKind::FiniteDifference,
        PredictorKind::None,
        PredictorKind::Kalman,
    ] {
        assert_eq!(PredictorKind::from_name(kind.name()), Some(kind));
    }
    assert_eq!(PredictorKind::from_name("kalman?"), None);
}
