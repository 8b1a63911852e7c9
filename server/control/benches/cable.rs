//! One catenary forward solve (cold and warm), one inverse, and the sag-compensated
//! six-cable command for one cabin pose on the paper's track.

use criterion::{Criterion, criterion_group, criterion_main};
use feedtrack_control::cable_robot::{CableRobot, Wrench};
use feedtrack_control::catenary::{ElasticCable, SolverOptions, Span};
use feedtrack_control::stewart::{Stewart, StewartConfig};
use feedtrack_control::trajectory::Track;
use std::hint::black_box;

fn catenary(c: &mut Criterion) {
    let cable = ElasticCable::fifty_metre_model();
    let options = SolverOptions::default();
    let span = Span::new(24.0, 14.5);
    let l0 = 28.0;
    let solved = cable.solve(span, l0, &options, None).unwrap();
    // One tick's worth of cabin motion: 5 mm/s for 1 ms.
    let nearby = Span::new(span.horizontal_m + 3e-6, span.vertical_m - 4e-6);
    c.bench_function("catenary forward, cold", |b| {
        b.iter(|| cable.solve(black_box(span), black_box(l0), &options, None))
    });
    c.bench_function("catenary forward, warm", |b| {
        b.iter(|| {
            cable.solve(
                black_box(nearby),
                black_box(l0),
                &options,
                Some(solved.lower_end()),
            )
        })
    });
    c.bench_function("catenary inverse", |b| {
        b.iter(|| cable.unstretched_length(black_box(span), black_box(solved.lower_end())))
    });
}

fn six_cables(c: &mut Criterion) {
    let robot = CableRobot::fifty_metre_model();
    let track = Track::paper();
    let home = Stewart::new(&StewartConfig::default()).home;
    let t_s = 0.3 * track.duration_s();
    let pose = track.nominal_cabin_pose_at(t_s, &home);
    let next = track.nominal_cabin_pose_at(t_s + 1e-3, &home);
    let extra = Wrench::zeros();
    let last = robot.sag_compensated(&pose, &extra, None).unwrap();
    c.bench_function("straight statics, one pose", |b| {
        b.iter(|| robot.straight_statics(black_box(&pose), &extra))
    });
    c.bench_function("sag-compensated command, cold", |b| {
        b.iter(|| robot.sag_compensated(black_box(&pose), &extra, None))
    });
    c.bench_function("sag-compensated command, warm from the last tick", |b| {
        b.iter(|| robot.sag_compensated(black_box(&next), &extra, Some(&last)))
    });
}

criterion_group!(benches, catenary, six_cables);
criterion_main!(benches);
