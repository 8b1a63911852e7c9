//! A plant step allocates nothing: the real-time loop calls it every millisecond.

mod common;

use feedtrack_plant::PlantConfig;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_and_commanding_the_plant_allocates_nothing() {
    let (_, cables, legs) = common::start();
    let mut plant = common::plant(&PlantConfig::fifty_metre_model(), 4);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 0..2000 {
        let d = 1e-6 * k as f64;
        plant.command_legs(&legs.add_scalar(d));
        plant.command_winches(&cables.add_scalar(d));
        plant.step(0.001);
        std::hint::black_box(plant.take_tracker_sample());
        std::hint::black_box(plant.leg_feedback());
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations during 2000 steps");
}
