//! The loop's thread allocates nothing once started: a counting global allocator
//! counts only on that thread (a thread-local switch the loop's `thread_init` hook
//! turns on), through idling, a run, a gain change, a stop, an E-stop and a reset.

use std::time::Duration;

use crate::common::*;
use feedtrack_plant::faults::FaultKind;
use feedtrack_rt::commands::{FaultRequest, FaultStart};
use feedtrack_rt::{Command, LoopConfig, ModeKind, SimOptions};
use feedtrack_testkit::alloc::{CountingAllocator, allocations, count_on_this_thread};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn the_loop_thread_allocates_nothing_after_start_up() {
    let track = short_track(0.1);
    let config = LoopConfig {
        thread_init: Some(count_on_this_thread),
        ..test_config()
    };
    let rt = spawn(&track, config, SimOptions::default());
    let mut telemetry = rt.take_telemetry().unwrap();
    let mut events = rt.take_events().unwrap();
    let (mut samples, mut seen) = (Vec::new(), Vec::new());
    wait_for_tracker(&rt);
    assert!(rt.counters().ticks > 0);
    rt.start(
        rt.prepare_start(1, *rt.controller_config(), track, 0.2)
            .unwrap(),
    )
    .unwrap();
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(600),
    );
    let mut gains = rt.initial_gains();
    gains.supervisor.initial[2].kp = 0.5;
    gains.executive[1].kp = 50.0;
    gains.length_td = gains.length_td.with_delta(30.0).unwrap();
    rt.set_gains(gains).unwrap();
    rt.set_supervisor_enabled(false).unwrap();
    // Injecting and clearing device faults happens on the loop's thread too.
    for kind in [
        FaultKind::TrackerNoise {
            sigma_m: 1e-5,
            sigma_rad: 0.0,
        },
        FaultKind::Gust {
            force_n: nalgebra::Vector3::new(5.0, 0.0, 0.0),
            rise_s: 0.05,
        },
    ] {
        rt.request(Command::InjectFault(FaultRequest {
            kind,
            start: FaultStart::Now,
            duration_s: 0.1,
        }))
        .unwrap();
    }
    rt.request(Command::ClearFaults).unwrap();
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(200),
    );
    rt.stop().unwrap();
    wait_for_mode(&rt, ModeKind::Idle, Duration::from_secs(5));
    rt.estop().unwrap();
    rt.reset().unwrap();
    assert!(rt.stop().is_err());
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(200),
    );
    // Read before the shutdown: the loop's exit copies its histogram for the report.
    let counted = allocations();
    assert!(
        samples
            .iter()
            .any(|s| s.mode == ModeKind::Tracking && s.sample.t_s > 0.3)
    );
    assert!(rt.counters().ticks > 1000);
    assert_eq!(counted, 0, "allocations on the loop's thread");
    rt.shutdown().unwrap();
}
