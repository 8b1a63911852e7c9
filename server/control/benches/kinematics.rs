//! Inverse and forward kinematics of the Stewart platform and of the suppositional
//! manipulator, and one prediction step. Figures go to docs/PERFORMANCE.md.

use criterion::{Criterion, criterion_group, criterion_main};
use feedtrack_control::Pose;
use feedtrack_control::predictor::{PaperPredictor, PaperPredictorConfig, Predictor};
use feedtrack_control::stewart::{Stewart, StewartConfig};
use feedtrack_control::trajectory::Track;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;

fn kinematics(c: &mut Criterion) {
    let s = Stewart::new(&StewartConfig::default());
    let target = Pose::from_parts(
        Translation3::from(s.home.translation.vector + Vector3::new(0.03, -0.02, 0.04)),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.01, -0.02, 0.015)),
    );
    let legs = s.geometry.inverse(&target);
    // Warm start: the pose one 1 kHz tick earlier, the platform moving at 0.3 m/s and
    // turning at 0.1 rad/s, the fastest the actuators allow.
    let previous = Pose::from_parts(
        Translation3::from(target.translation.vector - Vector3::new(0.0003, 0.0, 0.0)),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0001, 0.0, 0.0)) * target.rotation,
    );
    c.bench_function("stewart_ik", |b| {
        b.iter(|| s.geometry.inverse(black_box(&target)))
    });
    c.bench_function("stewart_ik_jacobian", |b| {
        b.iter(|| s.geometry.inverse_with_jacobian(black_box(&target)))
    });
    c.bench_function("stewart_fk_warm", |b| {
        b.iter(|| {
            s.geometry
                .forward(black_box(&legs), black_box(&previous), &s.newton)
                .unwrap()
        })
    });
    c.bench_function("stewart_fk_cold_from_home", |b| {
        b.iter(|| {
            s.geometry
                .forward(black_box(&legs), black_box(&s.home), &s.newton)
                .unwrap()
        })
    });
    // What every tick adds to check its command: the closest of the 15 leg pairs and the
    // twelve joint angles.
    c.bench_function("stewart_margins", |b| {
        b.iter(|| s.margins(black_box(&target)))
    });

    let track = Track::paper();
    let home = Pose::translation(0.0, 0.0, -0.63);
    let mut predictor = PaperPredictor::new(&PaperPredictorConfig::default());
    for k in 0..330 {
        let t = k as f64 / 330.0;
        predictor
            .update(t, &track.nominal_cabin_pose_at(t, &home))
            .unwrap();
    }
    let mut k = 330;
    c.bench_function("paper_predictor_update_and_predict", |b| {
        b.iter(|| {
            let t = k as f64 / 330.0;
            k += 1;
            predictor
                .update(t, &track.nominal_cabin_pose_at(t, &home))
                .unwrap();
            predictor.predict(black_box(t + 0.003)).unwrap()
        })
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
