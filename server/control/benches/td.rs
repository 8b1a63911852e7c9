//! Costs of the per-tick pieces of the supervisory layer: one serial tracking
//! differentiator step, one six-channel supervisor update, one six-leg shaping and one
//! executive servo sample.

use criterion::{Criterion, criterion_group, criterion_main};
use feedtrack_control::Legs;
use feedtrack_control::aipid::{AipidConfig, Supervisor};
use feedtrack_control::executive::{ExecutiveServo, ServoGains, ServoScaling};
use feedtrack_control::limits::{LimitsConfig, Shaper};
use feedtrack_control::td::SerialTd;
use std::hint::black_box;

const DT: f64 = 1e-3;

fn sway(k: u64) -> f64 {
    0.737 + 0.02 * (k as f64 * 0.0038).sin()
}

fn benches(c: &mut Criterion) {
    let mut td = SerialTd::cabin_leg();
    let mut k = 0u64;
    c.bench_function("serial_td_step", |b| {
        b.iter(|| {
            k += 1;
            black_box(td.update(black_box(sway(k))).unwrap())
        })
    });

    let mut sup = Supervisor::new(AipidConfig::default()).unwrap();
    let mut k = 0u64;
    c.bench_function("supervisor_update_6", |b| {
        b.iter(|| {
            k += 1;
            let now = Legs::repeat(sway(k));
            let measured = Legs::repeat(sway(k) - 1e-4);
            let next = Legs::repeat(sway(k + 1));
            black_box(
                sup.update(black_box(&now), black_box(&measured), black_box(&next), DT)
                    .unwrap(),
            )
        })
    });

    let cfg = LimitsConfig::paper_actuator(0.737).unwrap();
    let mut shaper = Shaper::new(cfg, &Legs::repeat(0.737));
    let mut k = 0u64;
    c.bench_function("shaper_shape_6", |b| {
        b.iter(|| {
            k += 1;
            // Alternates slow tracking with jumps, so both paths are timed.
            let jump = if (k / 500).is_multiple_of(2) {
                0.0
            } else {
                0.01
            };
            let target = Legs::repeat(sway(k) + jump);
            black_box(shaper.shape(black_box(&target), DT).unwrap())
        })
    });

    let scaling = ServoScaling::default();
    let mut servo = ExecutiveServo::new(ServoGains::table_i(0, &scaling), scaling);
    let mut k = 0u64;
    c.bench_function("executive_servo_sample", |b| {
        b.iter(|| {
            k += 1;
            black_box(servo.update(black_box(sway(k)), 0.005, 0.0, black_box(sway(k) - 1e-6)))
        })
    });
}

criterion_group!(supervisory, benches);
criterion_main!(supervisory);
