//! `Controller::tick` must not touch the heap: a counting global allocator in this test
//! binary sees every allocation made while ticks run.

mod common;

use common::run_closed_loop;
use feedtrack_control::Legs;
use feedtrack_control::controller::{Controller, ControllerConfig};
use feedtrack_control::predictor::PredictorKind;
use feedtrack_control::trajectory::Track;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

thread_local! {
    // Per thread: the test harness's own thread allocates while the test runs.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn counting() -> bool {
    COUNTING.with(Cell::get)
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static TRAP: AtomicBool = AtomicBool::new(false);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            if TRAP.load(Ordering::Relaxed) {
                std::process::abort();
            }
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ticks_allocate_nothing_with_any_predictor_and_through_alarms_and_faults() {
    TRAP.store(std::env::var_os("ALLOC_TRAP").is_some(), Ordering::SeqCst);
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
            run_closed_loop(&mut c, 3000, bias, 11, |k, out, _| {
                // Count only inside ticks: switch on after the first, whose output the
                // harness already holds.
                if k == 0 {
                    ALLOCATIONS.store(0, Ordering::SeqCst);
                    COUNTING.with(|c| c.set(true));
                }
                ticks += 1;
                faults += out.fault.is_some() as usize;
            });
            COUNTING.with(|c| c.set(false));
            let n = ALLOCATIONS.load(Ordering::SeqCst);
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
