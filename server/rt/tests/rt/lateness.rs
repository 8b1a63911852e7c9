//! Lateness of the loop over ten seconds with the real-time policy (SCHED_FIFO and
//! pinning where permitted) while a run tracks. Measured, not asserted beyond sanity:
//! run it by hand with `cargo test -p feedtrack-rt --release --test rt -- --ignored --nocapture lateness`.

use std::time::Duration;

use crate::common::*;
use feedtrack_rt::lateness::summarise;
use feedtrack_rt::{LoopConfig, SimOptions};

#[test]
#[ignore = "ten seconds of wall clock; a measurement, run by hand"]
fn lateness_over_ten_seconds_of_tracking() {
    measure(LoopConfig::default());
}

#[test]
#[ignore = "ten seconds of wall clock; a measurement, run by hand"]
fn lateness_over_ten_seconds_of_tracking_with_ordinary_scheduling() {
    measure(test_config());
}

fn measure(config: LoopConfig) {
    let track = short_track(0.5);
    let rt = spawn(&track, config, SimOptions::default());
    println!("policy: {}", rt.obtained());
    let mut telemetry = rt.take_telemetry().unwrap();
    let mut events = rt.take_events().unwrap();
    let (mut samples, mut seen) = (Vec::new(), Vec::new());
    wait_for_tracker(&rt);
    rt.start(
        rt.prepare_start(1, *rt.controller_config(), track, 0.5)
            .unwrap(),
    )
    .unwrap();
    for _ in 0..100 {
        pump(
            &mut telemetry,
            &mut events,
            &mut samples,
            &mut seen,
            Duration::from_millis(100),
        );
        samples.clear();
    }
    let c = rt.counters();
    let report = rt.shutdown().unwrap();
    let s = summarise(&report.lateness);
    println!(
        "ticks {} missed {} p50 {:.1} µs p99 {:.1} µs p99.9 {:.1} µs max {:.1} µs; telemetry dropped {}",
        s.ticks,
        report.missed_deadlines,
        s.p50_us,
        s.p99_us,
        s.p999_us,
        s.max_us,
        c.telemetry_dropped
    );
    let t = summarise(&report.compute);
    println!(
        "tick duration (with the plant step): p50 {:.1} µs p99 {:.1} µs max {:.1} µs",
        t.p50_us, t.p99_us, t.max_us
    );
    assert!(s.ticks > 9000);
}
