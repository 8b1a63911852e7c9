//! A plant step allocates nothing: the real-time loop calls it every millisecond.

mod common;

use feedtrack_plant::PlantConfig;
use feedtrack_testkit::alloc::{CountingAllocator, counted};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn stepping_and_commanding_the_plant_allocates_nothing() {
    let (_, cables, legs) = common::start();
    let mut plant = common::plant(&PlantConfig::fifty_metre_model(), 4);
    let ((), n) = counted(|| {
        for k in 0..2000 {
            let d = 1e-6 * k as f64;
            plant.command_legs(&legs.add_scalar(d));
            plant.command_winches(&cables.add_scalar(d));
            plant.step(0.001);
            std::hint::black_box(plant.take_tracker_sample());
            std::hint::black_box(plant.leg_feedback());
        }
    });
    assert_eq!(n, 0, "allocations during 2000 steps");
}
