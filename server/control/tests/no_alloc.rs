//! `Controller::tick` must not touch the heap: a counting global allocator in this test
//! binary sees every allocation made while ticks run.

mod common;

use common::run_closed_loop;
use feedtrack_control::Legs;
use feedtrack_control::controller::{Controller, ControllerConfig};
use feedtrack_control::predictor::PredictorKind;
use feedtrack_control::trajectory::Track;
use feedtrack_testkit::alloc::{
    CountingAllocator, abort_on_allocation, allocations, count_on_this_thread,
    stop_counting_on_this_thread,
};
use nalgebra::Vector3;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn ticks_allocate_nothing_with_any_predictor_and_through_alarms_and_faults() {
    abort_on_allocation(std::env::var_os("ALLOC_TRAP").is_some());
    for kind in [
        PredictorKind::Paper,
        PredictorKind::FiniteDifference,
        PredictorKind::None,
        PredictorKind::Kalman,
    ] {
        for bias in [
            Vector3::zeros(),
            Vector3::new(0.07, 0.0, 0.0),
            Vector3::new(0.3, 0.0, 0.0),
        ] {
            let config = ControllerConfig {
                predictor: kind,
                ..ControllerConfig::fifty_metre_model()
            };
            let legs = Legs::repeat(config.home_leg_length_m());
            let mut c = Controller::new(config, Track::paper(), &legs).unwrap();
            let mut ticks = 0;
            let mut faults = 0;
            let mut before = 0;
            run_closed_loop(&mut c, 3000, bias, 11, |k, out, _| {
                // Count only inside ticks: switch on after the first, whose output the
                // harness already holds.
                if k == 0 {
                    before = allocations();
                    count_on_this_thread();
                }
                ticks += 1;
                faults += out.fault.is_some() as usize;
            });
            stop_counting_on_this_thread();
            let n = allocations() - before;
            assert_eq!(
                n,
                0,
                "{} with bias {bias:?}: {n} allocations in {ticks} ticks",
                kind.name()
            );
            if bias.x > 0.2 {
                assert!(faults > 0, "the far-off case exercises the fault path");
            }
        }
    }
}
