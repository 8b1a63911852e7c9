//! The real-time loop itself: one OS thread, a fixed period, absolute deadlines, and
//! per tick — commands, read, [`Machine::tick`], write, publish, advance the simulator.
//!
//! Nothing in a tick allocates, locks, logs or waits: the queues are bounded and
//! lock-free (`rtrb`), the status and lateness snapshots go through triple buffers, the
//! counters are atomics, and a full queue counts a drop instead of blocking.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, Ordering};
use std::time::Duration;

use feedtrack_control::Legs;
use feedtrack_control::telemetry::TelemetrySample;
use hdrhistogram::Histogram;

use super::commands::EventSink;
use super::commands::{
    Command, Event, FaultReason, FaultRequest, FaultStart, ModeKind, Refusal, Reply, Request,
};
use super::drivers::Drivers;
use super::lateness::LatenessRecorder;
use super::mode::{Machine, Readings};
use super::realtime_thread::{Obtained, RealtimePolicy};
use super::ticker::{Tick, Ticker};

/// How the loop runs (the period is the profile's `control.rate_hz`).
#[derive(Debug, Clone, Copy)]
pub struct LoopConfig {
    /// Scheduling, pinning and the spin before each deadline.
    pub policy: RealtimePolicy,
    /// Telemetry samples the queue holds, ticks (4096: four seconds at 1 kHz).
    pub telemetry_capacity: usize,
    /// Events the queue holds (1024: events come at most a few per tick, in bursts
    /// on mode changes, and the consumer drains them many times a second).
    pub event_capacity: usize,
    /// Commands (and replies) in flight.
    pub command_capacity: usize,
    /// Commands handled per tick at most, so a burst cannot stretch one tick.
    pub max_commands_per_tick: usize,
    /// The lateness histogram is published every this many ticks.
    pub lateness_publish_ticks: u64,
    /// How gain changes are watched and rolled back.
    pub guard: super::guard::GuardConfig,
    /// Called on the loop's thread once start-up is done, before the first tick (for
    /// instrumentation such as a counting allocator).
    pub thread_init: Option<fn()>,
}

impl Default for LoopConfig {
    fn default() -> Self {
        LoopConfig {
            policy: RealtimePolicy::realtime(),
            telemetry_capacity: 4096,
            event_capacity: 1024,
            command_capacity: 16,
            max_commands_per_tick: 4,
            lateness_publish_ticks: 100,
            guard: super::guard::GuardConfig::default(),
            thread_init: None,
        }
    }
}

/// One tick's telemetry with the loop's own fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtSample {
    /// Loop tick.
    pub tick: u64,
    /// Mode after the tick.
    pub mode: ModeKind,
    /// The run the tick belongs to.
    pub run_id: Option<u64>,
    /// Alarm bits raised this tick (`feedtrack_control::conditions::Alarms`).
    pub alarms: u16,
    /// The controller's sample (or the idle one), `loop_late_s` and `utc_unix_s` filled in.
    pub sample: TelemetrySample,
}

/// The loop's latest state, published every tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// Ticks done.
    pub ticks: u64,
    /// Mode.
    pub mode: ModeKind,
    /// Run in progress.
    pub run_id: Option<u64>,
    /// The latched fault.
    pub fault: Option<FaultReason>,
    /// Leg commands, m.
    pub leg_cmd: Legs,
    /// Leg lengths measured, m.
    pub leg_act: Legs,
    /// Cable commands, m.
    pub cable_cmd: Option<Legs>,
    /// The latest sample.
    pub sample: Option<TelemetrySample>,
}

/// Counters the rest of the program reads at any time (atomics, relaxed: each is
/// meaningful alone).
#[derive(Debug, Default)]
pub struct Counters {
    /// Ticks done.
    pub ticks: AtomicU64,
    /// Telemetry samples dropped because the queue was full.
    pub telemetry_dropped: AtomicU64,
    /// Events dropped because the queue was full.
    pub events_dropped: AtomicU64,
    /// Replies dropped because the reply queue was full.
    pub replies_dropped: AtomicU64,
    /// Ticks that started more than one period late.
    pub missed_deadlines: AtomicU64,
    /// Largest lateness so far, ns.
    pub max_late_ns: AtomicU64,
    /// Longest tick so far from its wake-up to its end (the simulator's step
    /// included), ns.
    pub max_compute_ns: AtomicU64,
    /// [`ModeKind`] as its number.
    pub mode: AtomicU8,
    /// The run in progress, [`u64::MAX`] for none.
    pub run_id: AtomicU64,
    /// Whether the loop is running.
    pub running: AtomicBool,
    /// E-stops asked for ([`crate::RtHandle::request_estop`]): the loop E-stops at the
    /// start of the first tick that sees this count move. An atomic and not the command
    /// queue, so asking takes no lock and cannot queue behind a command in flight.
    pub estop_requests: AtomicU64,
    /// The `estop_requests` count the loop has acted on, stored after the tick's status
    /// is published: whoever sees it reach their request sees the mode it produced.
    pub estops_done: AtomicU64,
    /// The id of the queued request its sender waits for, with [`TAKEN`] set by the loop
    /// when it takes it or [`WITHDRAWN`] by the sender when it gives up first: exactly one
    /// of the two wins, so a command is either acted on and answered, or never acted on.
    pub in_flight: AtomicU64,
    /// Queued commands the loop dropped unacted because their sender had withdrawn them.
    pub commands_withdrawn: AtomicU64,
}

/// Set in [`Counters::in_flight`] by the loop when it takes the request.
pub const TAKEN: u64 = 1 << 63;
/// Set in [`Counters::in_flight`] by the sender when it withdraws the request.
pub const WITHDRAWN: u64 = 1 << 62;

/// A plain copy of [`Counters`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CountersSnapshot {
    /// Ticks done.
    pub ticks: u64,
    /// Telemetry samples dropped.
    pub telemetry_dropped: u64,
    /// Events dropped.
    pub events_dropped: u64,
    /// Replies dropped.
    pub replies_dropped: u64,
    /// Ticks more than one period late.
    pub missed_deadlines: u64,
    /// Largest lateness, ns.
    pub max_late_ns: u64,
    /// Longest tick, ns.
    pub max_compute_ns: u64,
    /// Mode.
    pub mode: ModeKind,
    /// Run in progress.
    pub run_id: Option<u64>,
    /// Whether the loop is running.
    pub running: bool,
}

impl Counters {
    /// Reads every counter.
    pub fn snapshot(&self) -> CountersSnapshot {
        let r = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let run = r(&self.run_id);
        CountersSnapshot {
            ticks: r(&self.ticks),
            telemetry_dropped: r(&self.telemetry_dropped),
            events_dropped: r(&self.events_dropped),
            replies_dropped: r(&self.replies_dropped),
            missed_deadlines: r(&self.missed_deadlines),
            max_late_ns: r(&self.max_late_ns),
            max_compute_ns: r(&self.max_compute_ns),
            mode: ModeKind::from_u8(self.mode.load(Ordering::Relaxed)).unwrap_or(ModeKind::Idle),
            run_id: (run != u64::MAX).then_some(run),
            running: self.running.load(Ordering::Relaxed),
        }
    }
}

/// What the loop leaves when it ends.
#[derive(Debug, Clone)]
pub struct LoopReport {
    /// What the thread obtained of the real-time policy.
    pub obtained: Obtained,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks more than one period late.
    pub missed_deadlines: u64,
    /// Lateness of every tick, ns.
    pub lateness: Histogram<u64>,
    /// Duration of every tick from wake-up to end, ns.
    pub compute: Histogram<u64>,
}

struct QueueSink<'a> {
    events: &'a mut rtrb::Producer<Event>,
    dropped: &'a AtomicU64,
}

impl EventSink for QueueSink<'_> {
    fn emit(&mut self, event: Event) {
        if self.events.push(event).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The loop's ends of every channel.
pub(super) struct Ends {
    pub commands: rtrb::Consumer<Request>,
    pub replies: rtrb::Producer<Reply>,
    pub telemetry: rtrb::Producer<RtSample>,
    pub events: rtrb::Producer<Event>,
    pub status: triple_buffer::Input<Status>,
    pub lateness: LatenessRecorder,
    /// Tick durations, ns; preallocated with the rest.
    pub compute: Histogram<u64>,
    pub counters: Arc<Counters>,
}

/// Hands a fault to the simulator with its start on the loop's clock.
fn inject_fault(
    drivers: &mut Drivers,
    machine: &Machine,
    f: FaultRequest,
    now_s: f64,
) -> Result<(), Refusal> {
    let sim = drivers.simulation.as_mut().ok_or(Refusal::NotSimulated)?;
    let start_s = match f.start {
        FaultStart::Now => now_s,
        FaultStart::LoopTime(t) => t,
        FaultStart::TrackTime(t) => machine
            .loop_time_of_track_time(t)
            .ok_or(Refusal::NoRunClock)?,
    };
    sim.inject_fault(feedtrack_plant::InjectedFault {
        kind: f.kind,
        // A track time already past starts the fault now.
        start_s: start_s.max(now_s),
        duration_s: f.duration_s,
    })
    .map_err(Refusal::Fault)
}

/// Runs the loop on the calling thread until a shutdown leaves the machine at rest.
pub(super) fn run(
    mut drivers: Drivers,
    mut machine: Machine,
    mut ends: Ends,
    config: &LoopConfig,
    period_s: f64,
    obtained: Obtained,
) -> LoopReport {
    let period_ns = (period_s * 1e9).round() as u64;
    let spin = Duration::from_secs_f64(config.policy.spin_s.max(0.0));
    let counters = ends.counters.clone();
    counters.running.store(true, Ordering::Relaxed);
    let mut ticker = Ticker::new(period_ns, spin);
    // Loop time 0 is the first deadline, one period from now.
    let unix_at_loop_zero_ns = crate::wall_clock::unix_ns() + period_ns;
    machine.set_unix_at_loop_zero_ns(unix_at_loop_zero_ns as i64);
    if let Some(links) = drivers.links.as_mut() {
        links.start_clock(unix_at_loop_zero_ns);
    }
    let mut max_compute_ns = 0u64;
    // From zero: an E-stop asked for before the first tick is acted on in it.
    let mut estops_seen = 0u64;
    let mut last_leg_step: Option<u64> = None;
    loop {
        let worst_before = ticker.max_late_ns();
        let Tick {
            index: k,
            woke,
            late_ns,
            missed,
        } = ticker.wait();
        ends.lateness.record(late_ns as i64);
        if missed {
            counters
                .missed_deadlines
                .store(ticker.missed_deadlines(), Ordering::Relaxed);
        }
        if late_ns > worst_before {
            counters.max_late_ns.store(late_ns, Ordering::Relaxed);
        }
        let now_s = k as f64 * period_s;
        let mut sink = QueueSink {
            events: &mut ends.events,
            dropped: &counters.events_dropped,
        };

        // An E-stop first, ahead of anything queued: it needs no reply queue, so it
        // never waits for one.
        let estops_wanted = counters.estop_requests.load(Ordering::Acquire);
        let estop_now = estops_wanted != estops_seen;
        if estop_now {
            estops_seen = estops_wanted;
            let result = machine.command(Command::EStop, k, now_s, &mut sink);
            let reply = Reply {
                id: 0,
                kind: super::commands::CommandKind::EStop,
                result,
            };
            sink.emit(Event::Command { tick: k, reply });
        }

        for _ in 0..config.max_commands_per_tick {
            let Ok(request) = ends.commands.pop() else {
                break;
            };
            // A request its sender withdrew (it stopped waiting) is dropped unacted.
            if counters
                .in_flight
                .compare_exchange(
                    request.id,
                    request.id | TAKEN,
                    Ordering::AcqRel,
                    Ordering::Acquire,
                )
                .is_err()
            {
                counters.commands_withdrawn.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            let kind = request.command.kind();
            let executive = match &request.command {
                super::commands::Command::SetGains(g) => Some(g.executive),
                _ => None,
            };
            let result = match request.command {
                Command::InjectFault(f) => inject_fault(&mut drivers, &machine, f, now_s),
                Command::ClearFaults => match drivers.simulation.as_mut() {
                    Some(sim) => {
                        sim.clear_faults();
                        Ok(())
                    }
                    None => Err(Refusal::NotSimulated),
                },
                command => machine.command(command, k, now_s, &mut sink),
            };
            if let (Some(gains), Ok(())) = (executive, result) {
                drivers.actuators.set_servo_gains(&gains);
            }
            // Before the reply, so whoever reads the reply sees the mode it produced.
            counters.mode.store(machine.mode() as u8, Ordering::Relaxed);
            counters
                .run_id
                .store(machine.run_id().unwrap_or(u64::MAX), Ordering::Relaxed);
            let reply = Reply {
                id: request.id,
                kind,
                result,
            };
            if ends.replies.push(reply).is_err() {
                counters.replies_dropped.fetch_add(1, Ordering::Relaxed);
            }
            sink.emit(Event::Command { tick: k, reply });
        }

        // A device that restarted is taken back only while no track uses what it says.
        let allow_restarts = !matches!(machine.mode(), ModeKind::Tracking | ModeKind::Stopping);
        let link_lost = drivers.links.as_mut().and_then(|l| {
            l.begin_tick(k, now_s, allow_restarts);
            l.lost()
        });
        let cable_tensions_n = drivers.winches.tensions_n();
        let cabin = drivers.tracker.newest();
        let legs = drivers.actuators.read();
        // Tick k reads what the command of tick k − 1 did; a drive that says it was
        // following an older one is that many ticks late.
        let legs_lag_ticks = legs.answers_tick.map_or(0, |t| {
            k.saturating_sub(1).saturating_sub(t).min(u32::MAX as u64) as u32
        });
        // The drives' steps since the last tick's reading: one a tick without a clock
        // of their own.
        let legs_steps = match (legs.step, last_leg_step) {
            (Some(now), Some(before)) => now.saturating_sub(before).min(u32::MAX as u64) as u32,
            _ => 1,
        };
        last_leg_step = legs.step;
        let truth = drivers.simulation.as_ref().map(|s| s.truth());
        let step = machine.tick(
            k,
            &Readings {
                now_s,
                cabin,
                legs: legs.lengths_m,
                truth,
                cable_tensions_n,
                link_lost,
                legs_lag_ticks,
                legs_steps,
            },
            &mut sink,
        );
        if let Some(gains) = machine.take_rolled_back_executive() {
            drivers.actuators.set_servo_gains(&gains);
        }
        drivers.actuators.command(&step.legs);
        if let Some(cables) = step.cables {
            drivers.winches.command(&cables);
        }

        let mut sample = step.sample;
        sample.loop_late_s = late_ns as f64 * 1e-9;
        // The tick's UTC is the console's clock when it ran (a vDSO read, no syscall):
        // on a clocked track the same instant as the track's, within the lateness.
        sample.utc_unix_s = crate::wall_clock::unix_ns() as f64 * 1e-9;
        let mode = machine.mode();
        let run_id = machine.run_id();
        let out = RtSample {
            tick: k,
            mode,
            run_id,
            alarms: step.alarms,
            sample,
        };
        if ends.telemetry.push(out).is_err() {
            counters.telemetry_dropped.fetch_add(1, Ordering::Relaxed);
        }
        let status = ends.status.input_buffer_mut();
        *status = Status {
            ticks: k + 1,
            mode,
            run_id,
            fault: machine.fault(),
            leg_cmd: step.legs,
            leg_act: legs.lengths_m,
            cable_cmd: step.cables,
            sample: Some(sample),
        };
        ends.status.publish();
        counters.mode.store(mode as u8, Ordering::Relaxed);
        counters
            .run_id
            .store(run_id.unwrap_or(u64::MAX), Ordering::Relaxed);
        counters.ticks.store(k + 1, Ordering::Relaxed);
        if estop_now {
            counters.estops_done.store(estops_wanted, Ordering::Release);
        }
        if k.is_multiple_of(config.lateness_publish_ticks.max(1)) {
            ends.lateness.publish();
        }

        if let Some(sim) = drivers.simulation.as_mut() {
            sim.advance(period_s);
        }
        let compute_ns = woke.elapsed().as_nanos() as u64;
        ends.compute.saturating_record(compute_ns);
        if compute_ns > max_compute_ns {
            max_compute_ns = compute_ns;
            counters.max_compute_ns.store(compute_ns, Ordering::Relaxed);
        }
        if machine.shutting_down() && machine.at_rest() {
            break;
        }
    }
    ends.lateness.publish();
    counters.running.store(false, Ordering::Relaxed);
    LoopReport {
        obtained,
        ticks: ticker.ticks(),
        missed_deadlines: ticker.missed_deadlines(),
        lateness: ends.lateness.histogram().clone(),
        compute: ends.compute,
    }
}
