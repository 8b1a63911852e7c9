//! The real-time loop with the sim drivers: runs, gain changes, stops, E-stops, faults
//! and a consumer that never drains. Wall-clock bounds are loose on purpose: the machine
//! is a shared VM.

use std::sync::atomic::Ordering;
use std::time::Duration;

use crate::common::*;
use feedtrack_control::conditions::Fault;
use feedtrack_rt::commands::FaultReason;
use feedtrack_rt::{Event, LoopConfig, ModeKind, Refusal, RequestError, RunOutcome, SimOptions};

const RUN: u64 = 42;

#[test]
fn a_run_tracks_takes_a_gain_change_and_stops_to_idle() {
    let track = short_track(0.1);
    let rt = spawn(&track, test_config(), SimOptions::default());
    let mut telemetry = rt.take_telemetry().unwrap();
    let mut events = rt.take_events().unwrap();
    assert!(rt.take_telemetry().is_none(), "taken once");
    wait_for_tracker(&rt);
    let (mut samples, mut seen) = (Vec::new(), Vec::new());

    let start = rt
        .prepare_start(RUN, *rt.controller_config(), track, 0.3)
        .unwrap();
    rt.start(start.clone()).unwrap();
    assert_eq!(
        rt.start(start),
        Err(RequestError::Refused(Refusal::NotIdle {
            mode: ModeKind::Tracking
        }))
    );
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(1200),
    );

    let mut gains = rt.initial_gains();
    for g in &mut gains.supervisor.initial {
        g.kp = 0.8;
    }
    gains.supervisor.min.kp = 0.8;
    gains.supervisor.max.kp = 0.8;
    gains.supervisor.gamma = 0.0;
    rt.set_gains(gains).unwrap();
    let mut bad = gains;
    bad.supervisor.max.kp = f64::NAN;
    assert!(matches!(
        rt.set_gains(bad),
        Err(RequestError::Refused(Refusal::InvalidGains(_)))
    ));
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(300),
    );
    rt.stop().unwrap();
    wait_for_mode(&rt, ModeKind::Idle, Duration::from_secs(5));
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(50),
    );

    let on_track: Vec<_> = samples
        .iter()
        .filter(|s| s.mode == ModeKind::Tracking && s.sample.t_s >= 0.0)
        .collect();
    assert!(
        on_track.len() > 500,
        "{} samples on the track",
        on_track.len()
    );
    assert!(on_track.iter().all(|s| s.run_id == Some(RUN)));
    let first = on_track.first().unwrap().sample.hour_angle_rad;
    let last = on_track.last().unwrap().sample.hour_angle_rad;
    assert!(
        (first - track.hour_angle_start_rad()).abs() < 1e-3 && last > first + 0.02f64.to_radians(),
        "hour angle {first} → {last}"
    );
    // Ticks in order, none lost: the consumer kept up.
    assert!(samples.windows(2).all(|w| w[1].tick == w[0].tick + 1));
    assert_eq!(rt.counters().telemetry_dropped, 0);
    // Before the change the supervisor adapted from 0.3; after it, 0.8 frozen.
    let kp = |s: &&feedtrack_rt::RtSample| s.sample.kp[0];
    assert!(on_track.iter().take(100).all(|s| (kp(s) - 0.8).abs() > 0.1));
    assert!(on_track.iter().rev().take(100).all(|s| kp(s) == 0.8));
    let errors: Vec<f64> = on_track.iter().map(|s| s.sample.feed_pos_err_m).collect();
    let worst = errors.iter().cloned().fold(0.0, f64::max);
    assert!(worst < 0.01, "feed error up to {worst} m");
    assert!(
        on_track
            .iter()
            .all(|s| s.sample.feed_true.translation.x.is_finite())
    );
    assert!(
        samples
            .iter()
            .any(|s| s.mode == ModeKind::Stopping && s.run_id == Some(RUN))
    );

    let modes: Vec<_> = seen
        .iter()
        .filter_map(|e| match e {
            Event::ModeChanged { from, to, .. } => Some((*from, *to)),
            _ => None,
        })
        .collect();
    assert_eq!(
        modes,
        [
            (ModeKind::Idle, ModeKind::Tracking),
            (ModeKind::Tracking, ModeKind::Stopping),
            (ModeKind::Stopping, ModeKind::Idle)
        ]
    );
    assert!(seen.iter().any(|e| matches!(
        e,
        Event::RunEnded {
            run_id: RUN,
            outcome: RunOutcome::Stopped,
            ..
        }
    )));
    let commands = seen
        .iter()
        .filter(|e| matches!(e, Event::Command { .. }))
        .count();
    // Start, the refused start, gains and stop; the bad gains never left the handle.
    assert_eq!(commands, 4);
    assert_eq!(rt.counters().events_dropped, 0);
    let report = rt.shutdown().unwrap();
    assert!(report.ticks > 1500);
}

#[test]
fn an_estop_freezes_the_leg_commands() {
    let track = short_track(0.1);
    let rt = spawn(&track, test_config(), SimOptions::default());
    let mut telemetry = rt.take_telemetry().unwrap();
    let mut events = rt.take_events().unwrap();
    wait_for_tracker(&rt);
    let (mut samples, mut seen) = (Vec::new(), Vec::new());
    rt.start(
        rt.prepare_start(RUN, *rt.controller_config(), track, 0.2)
            .unwrap(),
    )
    .unwrap();
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(500),
    );
    rt.estop().unwrap();
    samples.clear();
    pump(
        &mut telemetry,
        &mut events,
        &mut samples,
        &mut seen,
        Duration::from_millis(300),
    );
    let frozen: Vec<_> = samples
        .iter()
        .filter(|s| s.mode == ModeKind::EStopped)
        .collect();
    assert!(frozen.len() > 100);
    assert!(
        frozen
            .iter()
            .all(|s| s.sample.leg_cmd == frozen[0].sample.leg_cmd
                && s.sample.cable_cmd == frozen[0].sample.cable_cmd)
    );
    assert!(frozen.iter().all(|s| s.run_id.is_none()));
    assert!(seen.iter().any(|e| matches!(
        e,
        Event::RunEnded {
            run_id: RUN,
            outcome: RunOutcome::EStopped,
            ..
        }
    )));
    assert_eq!(
        rt.stop(),
        Err(RequestError::Refused(Refusal::NotTracking {
            mode: ModeKind::EStopped
        }))
    );
    rt.reset().unwrap();
    assert_eq!(rt.counters().mode, ModeKind::Idle);
}

#[test]
fn a_blocked_tracker_latches_a_fault_that_resets_once_it_sees_again() {
    let track = short_track(0.1);
    let options = SimOptions::default();
    let faults = options.faults.clone();
    let rt = spawn(&track, test_config(), options);
    let mut events = rt.take_events().unwrap();
    wait_for_tracker(&rt);
    rt.start(
        rt.prepare_start(RUN, *rt.controller_config(), track, 0.2)
            .unwrap(),
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    faults.tracker_blocked.store(true, Ordering::Relaxed);
    wait_for_mode(&rt, ModeKind::Fault, Duration::from_secs(2));
    let reason = rt.status().fault.unwrap();
    assert!(
        matches!(
            reason,
            FaultReason::Controller(Fault::TrackerTimeout { .. })
        ),
        "{reason:?}"
    );
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        rt.reset(),
        Err(RequestError::Refused(Refusal::CausePersists(reason)))
    );
    assert_eq!(rt.counters().mode, ModeKind::Fault);
    faults.tracker_blocked.store(false, Ordering::Relaxed);
    std::thread::sleep(Duration::from_millis(100));
    rt.reset().unwrap();
    assert_eq!(rt.counters().mode, ModeKind::Idle);
    let mut seen = Vec::new();
    while let Ok(e) = events.pop() {
        seen.push(e);
    }
    assert!(
        seen.iter()
            .any(|e| matches!(e, Event::Faulted { reason: r, .. } if *r == reason))
    );
    assert!(seen.iter().any(|e| matches!(
        e,
        Event::RunEnded {
            run_id: RUN,
            outcome: RunOutcome::Faulted(_),
            ..
        }
    )));
}

#[test]
fn a_consumer_that_never_drains_costs_drops_not_ticks() {
    let track = short_track(0.1);
    let config = LoopConfig {
        telemetry_capacity: 64,
        event_capacity: 4,
        ..test_config()
    };
    let rt = spawn(&track, config, SimOptions::default());
    // Taken and never read: the queues fill within a tenth of a second.
    let _telemetry = rt.take_telemetry().unwrap();
    let _events = rt.take_events().unwrap();
    wait_for_tracker(&rt);
    let before = rt.counters();
    std::thread::sleep(Duration::from_secs(1));
    // Commands still get their answers, each with an event nobody reads.
    for _ in 0..10 {
        assert!(rt.stop().is_err());
    }
    let after = rt.counters();
    let ticks = after.ticks - before.ticks;
    // 1 kHz: about 1000 ticks in a second; loose for a busy two-CPU VM.
    assert!((600..=1400).contains(&ticks), "{ticks} ticks in 1 s");
    assert!(after.telemetry_dropped >= after.ticks - 64, "{after:?}");
    assert!(after.events_dropped >= 6, "{after:?}");
    assert_eq!(after.replies_dropped, 0);
    let report = rt.shutdown().unwrap();
    assert_eq!(report.ticks, rt.counters().ticks);
}

#[test]
fn a_profile_naming_an_unknown_driver_kind_is_refused() {
    let mut profile = feedtrack_profile::Profile::default_sim();
    profile.drivers.winches.kind = "carrier-pigeon".into();
    let err = feedtrack_rt::RtHandle::spawn(&profile, test_config(), SimOptions::default())
        .err()
        .expect("refused");
    assert!(
        format!("{err:#}").contains("drivers.winches.kind"),
        "{err:#}"
    );
}

#[test]
fn a_command_withdrawn_before_the_loop_takes_it_never_acts() {
    use feedtrack_rt::Command;
    let track = short_track(0.1);
    let rt = spawn(&track, test_config(), SimOptions::default());
    let (mut withdrawn, mut taken) = (0, 0);
    for _ in 0..40 {
        // No time to wait: the sender gives up at once, mostly before the loop's tick.
        let result = rt.request_with_timeout(Command::EStop, Duration::ZERO);
        // Long enough for a command still in the queue to be taken by a tick.
        std::thread::sleep(Duration::from_millis(20));
        let mode = rt.status().mode;
        match result {
            Err(RequestError::Withdrawn(_)) => {
                withdrawn += 1;
                assert_eq!(mode, ModeKind::Idle, "a withdrawn E-stop acted");
            }
            Ok(()) => {
                taken += 1;
                assert_eq!(mode, ModeKind::EStopped);
                rt.reset().unwrap();
            }
            other => panic!("{other:?}"),
        }
    }
    eprintln!(
        "{withdrawn} withdrawn, {taken} taken; dropped by the loop: {}",
        rt.commands_withdrawn()
    );
    assert!(
        withdrawn > 0,
        "nothing was withdrawn: the check is not exercised"
    );
    assert_eq!(rt.commands_withdrawn(), withdrawn);
    // The lock-free E-stop after all of that.
    rt.estop().unwrap();
    assert_eq!(rt.status().mode, ModeKind::EStopped);
}
