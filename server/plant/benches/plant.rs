//! One 1 ms plant step on the paper's track, with the plant started in equilibrium at
//! the track's start and the commands held.

use criterion::{Criterion, criterion_group, criterion_main};
use feedtrack_control::Legs;
use feedtrack_control::cable_robot::Wrench;
use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::trajectory::Track;
use feedtrack_plant::{Plant, PlantConfig};
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let control = ControllerConfig::fifty_metre_model();
    let home = feedtrack_control::stewart::Stewart::new(&control.stewart);
    let start = Track::paper().nominal_cabin_pose_at(0.0, &home.home);
    let cables = control
        .cables
        .sag_compensated(&start, &Wrench::zeros(), None)
        .expect("the start is reachable")
        .unstretched_m;
    let legs = Legs::repeat(home.home_length_m);
    let mut plant = Plant::new(&PlantConfig::fifty_metre_model(), 1, &cables, &legs, &start)
        .expect("the plant starts");
    c.bench_function("plant step, 1 ms", |b| {
        b.iter(|| {
            plant.step(black_box(0.001));
            black_box(plant.take_tracker_sample());
        })
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
