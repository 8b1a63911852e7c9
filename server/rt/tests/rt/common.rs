//! Helpers of the real-time loop's tests: the default simulated profile with the cabin
//! parked at the start of a short piece of the paper's track, and queue drains.

use std::time::{Duration, Instant};

use feedtrack_control::stewart::Stewart;
use feedtrack_control::trajectory::{Track, TrackRate};
use feedtrack_profile::Profile;
use feedtrack_rt::realtime_thread::RealtimePolicy;
use feedtrack_rt::{Event, LoopConfig, ModeKind, RtHandle, RtSample, SimOptions};

/// The paper's track from H = −8° for `span_deg` at 10 mm/s.
pub fn short_track(span_deg: f64) -> Track {
    let paper = Track::paper();
    Track::new(
        *paper.site(),
        paper.declination_rad(),
        paper.hour_angle_start_rad(),
        paper.hour_angle_start_rad() + span_deg.to_radians(),
        TrackRate::FeedSpeed(0.01),
    )
    .unwrap()
}

/// A loop on the default simulated profile, ordinary scheduling, the cabin parked at
/// `track`'s start.
pub fn spawn(track: &Track, config: LoopConfig, options: SimOptions) -> RtHandle {
    let profile = Profile::default_sim();
    let controller = profile.controller_config().unwrap();
    let home = Stewart::new(&controller.stewart).home;
    let options = SimOptions {
        park_cabin: Some(track.nominal_cabin_pose_at(0.0, &home)),
        ..options
    };
    RtHandle::spawn(&profile, config, options).unwrap()
}

/// Loop settings for tests: ordinary scheduling (several loops share two CPUs).
pub fn test_config() -> LoopConfig {
    LoopConfig {
        policy: RealtimePolicy::ordinary(),
        ..LoopConfig::default()
    }
}

/// Collects telemetry and events for `duration`.
pub fn pump(
    telemetry: &mut rtrb::Consumer<RtSample>,
    events: &mut rtrb::Consumer<Event>,
    samples: &mut Vec<RtSample>,
    seen: &mut Vec<Event>,
    duration: Duration,
) {
    let end = Instant::now() + duration;
    loop {
        while let Ok(s) = telemetry.pop() {
            samples.push(s);
        }
        while let Ok(e) = events.pop() {
            seen.push(e);
        }
        if Instant::now() >= end {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits (loose bound) until the loop reports `mode`.
pub fn wait_for_mode(rt: &RtHandle, mode: ModeKind, within: Duration) {
    let end = Instant::now() + within;
    while rt.counters().mode != mode {
        assert!(
            Instant::now() < end,
            "not {mode} within {within:?}: {:?}",
            rt.status()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits until the tracker has delivered a sample the loop holds.
pub fn wait_for_tracker(rt: &RtHandle) {
    let end = Instant::now() + Duration::from_secs(5);
    while rt
        .status()
        .sample
        .is_none_or(|s| !s.cabin_meas.translation.x.is_finite())
    {
        assert!(Instant::now() < end, "no tracker sample");
        std::thread::sleep(Duration::from_millis(5));
    }
}
