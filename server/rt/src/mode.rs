//! The mode state machine that only the loop changes: idle, tracking, stopping, fault
//! (latched) and E-stopped, with the ramps that move the machine between them. Pure
//! logic on readings and commands — no clock, no drivers, no queues — so every
//! transition is tested directly.
//!
//! Nothing here allocates after construction: the run's controller arrives built, the
//! ramps are fixed-size, and events go to a caller's [`EventSink`].

use feedtrack_control::conditions::Fault;
use feedtrack_control::controller::{CabinSample, Controller, ControllerConfig, TickInput};
use feedtrack_control::interlocks::InterlockConfig;
use feedtrack_control::limits::{LimitsConfig, shape_leg};
use feedtrack_control::stewart::Stewart;
use feedtrack_control::telemetry::{TelemetrySample, unknown_pose};
use feedtrack_control::trajectory::Track;
use feedtrack_control::{Legs, Pose};

use super::alarms::AlarmEdges;
use super::commands::{
    Command, CommandResult, Event, EventSink, FaultReason, ModeKind, Refusal, RunOutcome,
    StartRequest,
};
use super::drivers::{LinkLoss, Truth};
use super::gain_set::GainSet;
use super::guard::{GainGuard, GuardConfig, Rollback};
use feedtrack_control::executive::ServoGains;

/// A leg of the stop ramp is home when within this distance, m (far below the
/// encoder's 0.6 µm count).
const HOME_TOLERANCE_M: f64 = 1e-9;

/// Largest difference between the held leg commands and a start request's, m.
const START_LEG_TOLERANCE_M: f64 = 1e-6;

/// The approach is skipped when the cables are already this close to the start, m.
const APPROACH_TOLERANCE_M: f64 = 1e-4;

/// What the machine needs of the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachineConfig {
    /// Control period, s.
    pub period_s: f64,
    /// Leg limits the stop ramp keeps.
    pub limits: LimitsConfig,
    /// Leg lengths of the platform at home, m.
    pub home_legs: Legs,
    /// A cabin sample older than this is stale, s.
    pub tracker_timeout_s: f64,
    /// The interlocks' levels, for deciding whether a fault's cause is gone.
    pub interlocks: InterlockConfig,
    /// How gain changes are watched.
    pub guard: GuardConfig,
}

impl MachineConfig {
    /// From the controller's configuration (the profile's).
    pub fn from_controller(c: &ControllerConfig) -> Self {
        let stewart = Stewart::new(&c.stewart);
        MachineConfig {
            period_s: c.period_s,
            limits: c.limits,
            home_legs: stewart.geometry.inverse(&stewart.home),
            tracker_timeout_s: c.tracker_timeout_s,
            interlocks: c.interlocks,
            guard: GuardConfig::default(),
        }
    }
}

/// The loop time at which a run's track time is zero: `ready_s` (the end of the approach
/// and the settling), or the loop time of its track's UTC start if that is later
/// (`unix_at_loop_zero_ns`: the Unix time of loop time 0, when known).
fn track_zero_s(unix_at_loop_zero_ns: Option<i64>, track: &Track, ready_s: f64) -> f64 {
    match (track.start_unix_ns(), unix_at_loop_zero_ns) {
        (Some(start), Some(zero)) => ready_s.max((start - zero) as f64 * 1e-9),
        _ => ready_s,
    }
}

/// What the drivers read this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readings {
    /// Loop time, s.
    pub now_s: f64,
    /// The newest cabin sample, if one came (loop clock).
    pub cabin: Option<CabinSample>,
    /// Leg lengths, m.
    pub legs: Legs,
    /// The simulator's truth, if any.
    pub truth: Option<Truth>,
    /// Cable tensions at the cabin, N, if the winch driver measures them.
    pub cable_tensions_n: Option<Legs>,
    /// A device on the network silent past its timeout, if any.
    pub link_lost: Option<LinkLoss>,
    /// How many ticks late the leg lengths answer the commands (`TickInput`).
    pub legs_lag_ticks: u32,
    /// How many of the drives' steps the leg lengths are newer than the last tick's
    /// (`TickInput`).
    pub legs_steps: u32,
}

/// What the drivers must write this tick, and its telemetry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Leg set-points, m.
    pub legs: Legs,
    /// Cable set-points, m, or `None` when no length is known to command.
    pub cables: Option<Legs>,
    /// Alarm bits raised this tick.
    pub alarms: u16,
    /// The tick's telemetry (its `loop_late_s` and `utc_unix_s` are the loop's to fill).
    pub sample: TelemetrySample,
}

/// A ramp of the six legs to a target at rest within the leg limits, from a moving
/// start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegRamp {
    command: Legs,
    velocity: Legs,
    target: Legs,
}

impl LegRamp {
    /// From `command` (m) moving at `velocity` (m/s) to `target` (m).
    pub fn new(command: Legs, velocity: Legs, target: Legs) -> Self {
        LegRamp {
            command,
            velocity,
            target,
        }
    }
    /// One period on: the next command, m.
    pub fn step(&mut self, limits: &LimitsConfig, dt: f64) -> Legs {
        for i in 0..6 {
            let s = shape_leg(
                limits,
                self.command[i],
                self.velocity[i],
                self.target[i],
                0.0,
                dt,
            );
            self.command[i] = s.command;
            self.velocity[i] = s.velocity;
        }
        self.command
    }
    /// Whether every leg is at the target and at rest.
    pub fn done(&self) -> bool {
        (self.command - self.target).amax() <= HOME_TOLERANCE_M && self.velocity.amax() <= 1e-9
    }
}

/// The approach: cable lengths from where they are to the track's start, all arriving
/// together, on a half-cosine in time so speed starts and ends at zero.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CableRamp {
    from: Legs,
    to: Legs,
    start_s: f64,
    duration_s: f64,
}

/// How long the approach to a track's start takes with the cables at `from` (none when
/// they are unknown or within the tolerance), at a peak cable speed of `max_speed_m_s`,
/// s: what the loop's ramp will take.
pub fn approach_duration_s(from: Option<Legs>, to: &Legs, max_speed_m_s: f64) -> f64 {
    match from {
        Some(from) if (from - to).amax() > APPROACH_TOLERANCE_M => {
            CableRamp::new(from, *to, 0.0, max_speed_m_s).duration_s
        }
        _ => 0.0,
    }
}

impl CableRamp {
    fn new(from: Legs, to: Legs, start_s: f64, max_speed_m_s: f64) -> Self {
        // Peak speed of the half-cosine is π/2 times the mean.
        let distance = (to - from).amax();
        let duration_s = std::f64::consts::FRAC_PI_2 * distance / max_speed_m_s.max(1e-6);
        CableRamp {
            from,
            to,
            start_s,
            duration_s,
        }
    }
    fn at(&self, now_s: f64) -> (Legs, bool) {
        let s = ((now_s - self.start_s) / self.duration_s).clamp(0.0, 1.0);
        let w = 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
        (self.from + (self.to - self.from) * w, s >= 1.0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// The winches move the cabin to the track's start; the legs hold.
    Approach(CableRamp),
    /// The controller runs at the track's start (negative track time).
    Settle,
    /// On the track.
    Track,
}

#[derive(Debug, Clone)]
struct Run {
    controller: Controller,
    phase: Phase,
    start_cables_m: Legs,
    settle_s: f64,
    /// Loop time of track time zero, s.
    t0_s: f64,
    /// Whether the controller has had its first tick.
    primed: bool,
}

#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // The controller lives inline: nothing to free.
enum State {
    Idle,
    Tracking(Run),
    Stopping(LegRamp),
    Fault { reason: FaultReason, ramp: LegRamp },
    EStopped,
}

/// The mode machine.
#[derive(Debug, Clone)]
pub struct Machine {
    cfg: MachineConfig,
    state: State,
    run_id: Option<u64>,
    outcome: Option<RunOutcome>,
    /// Loop time at which the current run's track time is zero: every sample of a run,
    /// the approach and the stop included, carries track time.
    run_t0_s: Option<f64>,
    leg_cmd: Legs,
    prev_leg_cmd: Legs,
    cable_cmd: Option<Legs>,
    last_cabin: Option<CabinSample>,
    legs_finite: bool,
    /// The last two leg readings and the last tensions, for a fault reset's checks.
    legs_now: Legs,
    legs_before: Legs,
    tensions_now: Option<Legs>,
    link_lost: Option<LinkLoss>,
    alarms: AlarmEdges,
    /// The gains in force, once the loop has been told them: what a rollback restores.
    gains: Option<GainSet>,
    guard: GainGuard,
    /// Executive filters a rollback restored, for the loop to give the drives.
    rolled_back_executive: Option<[ServoGains; 6]>,
    shutting_down: bool,
    tick: u64,
    /// Unix time of loop time 0, ns, once the loop has said (a track on the real clock
    /// starts at its UTC instant only then).
    unix_at_loop_zero_ns: Option<i64>,
}

impl Machine {
    /// Idle, holding the legs at `legs` (m, what the actuators read at start-up) and
    /// the cables at `cables` (m, what the winches report, if they do).
    pub fn new(cfg: MachineConfig, legs: Legs, cables: Option<Legs>) -> Self {
        Machine {
            cfg,
            state: State::Idle,
            run_id: None,
            outcome: None,
            run_t0_s: None,
            leg_cmd: legs,
            prev_leg_cmd: legs,
            cable_cmd: cables,
            last_cabin: None,
            legs_finite: legs.iter().all(|l| l.is_finite()),
            legs_now: legs,
            legs_before: legs,
            tensions_now: None,
            link_lost: None,
            alarms: AlarmEdges::default(),
            gains: None,
            guard: GainGuard::new(cfg.guard),
            rolled_back_executive: None,
            shutting_down: false,
            tick: 0,
            unix_at_loop_zero_ns: None,
        }
    }

    /// Tells the machine the Unix time of loop time 0, ns: a track whose time 0 is a
    /// UTC instant ([`Track::start_unix_ns`]) then starts its clock at that instant (or
    /// at once, if the approach and the settling end after it).
    pub fn set_unix_at_loop_zero_ns(&mut self, unix_ns: i64) {
        self.unix_at_loop_zero_ns = Some(unix_ns);
    }

    /// The gains in force at start-up (the profile's, the drives' filters as they
    /// report them): without them a change cannot be rolled back, so none is watched.
    pub fn set_gains_in_force(&mut self, gains: GainSet) {
        self.gains = Some(gains);
    }

    /// The gains in force, if known.
    pub fn gains_in_force(&self) -> Option<GainSet> {
        self.gains
    }

    /// The executive filters a rollback at the last tick restored, once: the loop
    /// gives them to the drives before it writes the tick's commands.
    pub fn take_rolled_back_executive(&mut self) -> Option<[ServoGains; 6]> {
        self.rolled_back_executive.take()
    }

    /// The mode now.
    pub fn mode(&self) -> ModeKind {
        match self.state {
            State::Idle => ModeKind::Idle,
            State::Tracking(_) => ModeKind::Tracking,
            State::Stopping(_) => ModeKind::Stopping,
            State::Fault { .. } => ModeKind::Fault,
            State::EStopped => ModeKind::EStopped,
        }
    }

    /// The latched fault, if in [`ModeKind::Fault`].
    pub fn fault(&self) -> Option<FaultReason> {
        match self.state {
            State::Fault { reason, .. } => Some(reason),
            _ => None,
        }
    }

    /// The run in progress (tracking, or its controlled stop), if any.
    pub fn run_id(&self) -> Option<u64> {
        self.run_id
    }

    /// The leg commands held or sent last, m.
    pub fn leg_command(&self) -> Legs {
        self.leg_cmd
    }

    /// The cable commands held or sent last, m.
    pub fn cable_command(&self) -> Option<Legs> {
        self.cable_cmd
    }

    /// Whether a shutdown was asked for.
    pub fn shutting_down(&self) -> bool {
        self.shutting_down
    }

    /// Whether the machine may be left alone: nothing moves under the loop's command.
    pub fn at_rest(&self) -> bool {
        match &self.state {
            State::Idle | State::EStopped => true,
            State::Fault { ramp, .. } => ramp.done(),
            State::Tracking(_) | State::Stopping(_) => false,
        }
    }

    /// Loop time of track time `track_s` of the current run, s; `None` without a run
    /// (or before its clock is known).
    pub fn loop_time_of_track_time(&self, track_s: f64) -> Option<f64> {
        self.run_t0_s.map(|t0| t0 + track_s)
    }

    fn tracker_fresh(&self, now_s: f64) -> bool {
        self.last_cabin
            .is_some_and(|s| now_s - s.t_s <= self.cfg.tracker_timeout_s)
    }

    fn set_state(&mut self, state: State, events: &mut impl EventSink) {
        let from = self.mode();
        self.state = state;
        let to = self.mode();
        if from != to {
            events.emit(Event::ModeChanged {
                tick: self.tick,
                from,
                to,
            });
        }
    }

    fn end_run(&mut self, events: &mut impl EventSink) {
        self.run_t0_s = None;
        if let (Some(run_id), Some(outcome)) = (self.run_id.take(), self.outcome.take()) {
            events.emit(Event::RunEnded {
                tick: self.tick,
                run_id,
                outcome,
            });
        }
    }

    fn stop_ramp(&self) -> LegRamp {
        let velocity = (self.leg_cmd - self.prev_leg_cmd) / self.cfg.period_s;
        LegRamp::new(self.leg_cmd, velocity, self.cfg.home_legs)
    }

    fn latch(&mut self, reason: FaultReason, events: &mut impl EventSink) {
        if self.run_id.is_some() && self.outcome.is_none() {
            self.outcome = Some(RunOutcome::Faulted(reason));
        }
        let ramp = self.stop_ramp();
        events.emit(Event::Faulted {
            tick: self.tick,
            reason,
        });
        self.set_state(State::Fault { reason, ramp }, events);
        if ramp.done() {
            self.end_run(events);
        }
    }

    /// Handles one command before tick `tick` at loop time `now_s`, s. Reports
    /// nothing itself: the caller sends the result.
    pub fn command(
        &mut self,
        command: Command,
        tick: u64,
        now_s: f64,
        events: &mut impl EventSink,
    ) -> CommandResult {
        self.tick = tick;
        let mode = self.mode();
        match command {
            Command::Start(request) => self.start(request, now_s, events),
            Command::Stop => match &self.state {
                State::Tracking(_) => {
                    self.outcome = Some(RunOutcome::Stopped);
                    let ramp = self.stop_ramp();
                    self.set_state(State::Stopping(ramp), events);
                    Ok(())
                }
                State::Stopping(_) => Ok(()),
                _ => Err(Refusal::NotTracking { mode }),
            },
            Command::EStop => {
                if self.run_id.is_some() && !matches!(self.outcome, Some(RunOutcome::Faulted(_))) {
                    self.outcome = Some(RunOutcome::EStopped);
                }
                self.set_state(State::EStopped, events);
                self.end_run(events);
                Ok(())
            }
            Command::Reset => match &self.state {
                State::EStopped => {
                    self.set_state(State::Idle, events);
                    Ok(())
                }
                State::Fault { reason, ramp } => {
                    if !ramp.done() {
                        return Err(Refusal::StopInProgress);
                    }
                    if self.cause_persists(reason, now_s) {
                        return Err(Refusal::CausePersists(*reason));
                    }
                    self.set_state(State::Idle, events);
                    Ok(())
                }
                _ => Err(Refusal::NothingToReset { mode }),
            },
            Command::SetGains(gains) => {
                gains.validate().map_err(Refusal::InvalidGains)?;
                if let State::Tracking(run) = &mut self.state {
                    run.controller
                        .set_tuning(gains.supervisor, gains.length_td, gains.rate_td)
                        .map_err(Refusal::InvalidGains)?;
                }
                // The drives take the executive gains from the loop, after this.
                if let Some(previous) = self.gains.replace(gains) {
                    self.guard.arm(previous, now_s);
                }
                events.emit(Event::GainsChanged {
                    tick,
                    gains,
                    run_id: self.run_id.filter(|_| mode == ModeKind::Tracking),
                });
                Ok(())
            }
            Command::SetSupervisorEnabled(on) => match &mut self.state {
                State::Tracking(run) => {
                    run.controller.supervisor_mut().set_enabled(on);
                    Ok(())
                }
                _ => Err(Refusal::NotTracking { mode }),
            },
            // The loop hands these to the simulator; the machine has no devices.
            Command::InjectFault(_) | Command::ClearFaults => Err(Refusal::NotSimulated),
            Command::Shutdown => {
                self.shutting_down = true;
                if let State::Tracking(_) = self.state {
                    self.outcome = Some(RunOutcome::Stopped);
                    let ramp = self.stop_ramp();
                    self.set_state(State::Stopping(ramp), events);
                }
                Ok(())
            }
        }
    }

    fn cause_persists(&self, reason: &FaultReason, now_s: f64) -> bool {
        match reason {
            FaultReason::Controller(Fault::NoCabinMeasurement | Fault::TrackerTimeout { .. }) => {
                !self.tracker_fresh(now_s)
            }
            FaultReason::Controller(Fault::NonFiniteLegs) => !self.legs_finite,
            FaultReason::Controller(Fault::FollowingError { .. }) => {
                let il = &self.cfg.interlocks;
                (0..6)
                    .any(|i| il.following_beyond_limit((self.legs_now[i] - self.leg_cmd[i]).abs()))
            }
            FaultReason::Controller(Fault::LegRunaway { .. }) => {
                let limit = self.cfg.interlocks.leg_speed_limit_m_s * self.cfg.period_s;
                let moved = (self.legs_now - self.legs_before).amax();
                moved.is_nan() || moved > limit
            }
            FaultReason::Controller(Fault::CableTension { .. } | Fault::NonFiniteTensions) => {
                self.tensions_now.is_some_and(|t| {
                    t.iter()
                        .any(|&x| self.cfg.interlocks.tension_beyond_limits(x))
                })
            }
            // The rest belong to the run, which is over once the stop has finished.
            FaultReason::Controller(_) => false,
            FaultReason::DeviceLink(_) => self.link_lost.is_some(),
        }
    }

    fn start(
        &mut self,
        request: StartRequest,
        now_s: f64,
        events: &mut impl EventSink,
    ) -> CommandResult {
        let mode = self.mode();
        if self.shutting_down {
            return Err(Refusal::ShuttingDown);
        }
        if mode != ModeKind::Idle {
            return Err(Refusal::NotIdle { mode });
        }
        let moved_m = (request.initial_legs - self.leg_cmd).amax();
        if moved_m.is_nan() || moved_m > START_LEG_TOLERANCE_M {
            return Err(Refusal::LegsMoved { moved_m });
        }
        if let Some(loss) = self.link_lost {
            return Err(Refusal::LinkLost(loss));
        }
        if !self.tracker_fresh(now_s) {
            return Err(Refusal::TrackerStale);
        }
        let phase = match self.cable_cmd {
            Some(from) if (from - request.start_cables_m).amax() > APPROACH_TOLERANCE_M => {
                Phase::Approach(CableRamp::new(
                    from,
                    request.start_cables_m,
                    now_s,
                    request.approach_speed_m_s,
                ))
            }
            _ => Phase::Settle,
        };
        let approach_s = match phase {
            Phase::Approach(ramp) => ramp.duration_s,
            _ => 0.0,
        };
        let t0_s = track_zero_s(
            self.unix_at_loop_zero_ns,
            request.controller.track(),
            now_s + approach_s + request.settle_s,
        );
        let run = Run {
            controller: request.controller,
            phase,
            start_cables_m: request.start_cables_m,
            settle_s: request.settle_s,
            t0_s,
            primed: false,
        };
        self.run_t0_s = Some(run.t0_s);
        self.run_id = Some(request.run_id);
        self.outcome = None;
        events.emit(Event::RunStarted {
            tick: self.tick,
            run_id: request.run_id,
        });
        self.set_state(State::Tracking(run), events);
        Ok(())
    }

    /// One tick: from this tick's readings, the commands to write and the telemetry.
    pub fn tick(&mut self, tick: u64, r: &Readings, events: &mut impl EventSink) -> Step {
        self.tick = tick;
        let dt = self.cfg.period_s;
        let previous_cabin = self.last_cabin;
        if let Some(s) = r.cabin {
            self.last_cabin = Some(s);
        }
        self.legs_finite = r.legs.iter().all(|l| l.is_finite());
        self.legs_before = self.legs_now;
        self.legs_now = r.legs;
        self.tensions_now = r.cable_tensions_n;
        self.link_lost = r.link_lost;
        let held = self.leg_cmd;
        if let Some(rollback) = self.guard.tick(&held, &r.legs, r.now_s, dt) {
            self.roll_back(rollback, events);
        }
        let mut alarms = 0u16;
        let mut sample = None;
        let mut next_state = None;
        let mut fault = None;
        let mut finished = false;
        match &mut self.state {
            State::Idle | State::EStopped => {}
            // A silent device: nothing it reports or is told can be trusted to arrive.
            State::Tracking(_) if r.link_lost.is_some() => {
                fault = r.link_lost.map(FaultReason::DeviceLink);
            }
            State::Tracking(run) => match run.phase {
                Phase::Approach(ramp) => {
                    let (cables, arrived) = ramp.at(r.now_s);
                    self.cable_cmd = Some(cables);
                    if arrived {
                        run.phase = Phase::Settle;
                        run.t0_s = track_zero_s(
                            self.unix_at_loop_zero_ns,
                            run.controller.track(),
                            r.now_s + run.settle_s,
                        );
                        self.run_t0_s = Some(run.t0_s);
                        self.cable_cmd = Some(run.start_cables_m);
                    }
                }
                Phase::Settle | Phase::Track => {
                    let t = r.now_s - run.t0_s;
                    if t >= 0.0 {
                        run.phase = Phase::Track;
                    }
                    let truth = r.truth;
                    // The first tick gets the newest sample even if it came before the
                    // run, so a run does not wait a tracker period to begin.
                    let cabin = if run.primed {
                        r.cabin
                    } else {
                        r.cabin.or(previous_cabin)
                    };
                    run.primed = true;
                    let out = run.controller.tick(&TickInput {
                        t_s: t,
                        cabin: cabin.map(|s| CabinSample {
                            t_s: s.t_s - run.t0_s,
                            pose: s.pose,
                        }),
                        legs: r.legs,
                        feed_true: truth.map_or_else(unknown_pose, |x| x.feed),
                        cabin_true: truth.map_or_else(unknown_pose, |x| x.cabin),
                        cable_tensions_n: r.cable_tensions_n,
                        legs_lag_ticks: r.legs_lag_ticks,
                        legs_steps: r.legs_steps,
                    });
                    alarms = out.alarms.bits();
                    match out.fault {
                        // Until the tracker's first sample the controller has nothing to
                        // work from: hold, as the batch run does while settling.
                        Some(Fault::NoCabinMeasurement) if run.phase == Phase::Settle => {}
                        Some(f) => fault = Some(FaultReason::Controller(f)),
                        None => {
                            self.leg_cmd = out.leg_cmd;
                            self.cable_cmd = Some(out.cable_cmd);
                            sample = Some(out.telemetry);
                            if t >= run.controller.track().duration_s() {
                                finished = true;
                            }
                        }
                    }
                    if sample.is_none() {
                        sample = Some(out.telemetry);
                    }
                }
            },
            State::Stopping(ramp) => {
                self.leg_cmd = ramp.step(&self.cfg.limits, dt);
                if ramp.done() {
                    next_state = Some(State::Idle);
                }
            }
            State::Fault { ramp, .. } => {
                if !ramp.done() {
                    self.leg_cmd = ramp.step(&self.cfg.limits, dt);
                    if ramp.done() {
                        self.end_run(events);
                    }
                }
            }
        }
        if let Some(reason) = fault {
            // The stop starts from the last command's motion (before `prev_leg_cmd`
            // moves on) and takes its first step now: holding the command for this
            // tick would stop a moving leg in one period, past its acceleration limit.
            self.latch(reason, events);
            if let State::Fault { ramp, .. } = &mut self.state
                && !ramp.done()
            {
                self.leg_cmd = ramp.step(&self.cfg.limits, dt);
            }
        }
        self.prev_leg_cmd = held;
        // A fault and the end of a track or of a stop never come in the same tick.
        if finished {
            self.outcome = Some(RunOutcome::Completed);
            let ramp = self.stop_ramp();
            self.set_state(State::Stopping(ramp), events);
        } else if let Some(state) = next_state {
            self.set_state(state, events);
            self.end_run(events);
        }
        self.alarms.update(alarms, r.now_s, tick, events);
        let mut sample = sample.unwrap_or_else(|| self.idle_sample(r));
        sample.leg_cmd = self.leg_cmd;
        if let Some(c) = self.cable_cmd {
            sample.cable_cmd = c;
        }
        Step {
            legs: self.leg_cmd,
            cables: self.cable_cmd,
            alarms,
            sample,
        }
    }

    /// Puts the previous gains back at this tick's boundary, as a `SetGains` would.
    fn roll_back(&mut self, rollback: Rollback, events: &mut impl EventSink) {
        let g = rollback.gains;
        if let State::Tracking(run) = &mut self.state {
            // They were in force before the change, so the controller took them then.
            let _ = run
                .controller
                .set_tuning(g.supervisor, g.length_td, g.rate_td);
        }
        self.gains = Some(g);
        self.rolled_back_executive = Some(g.executive);
        events.emit(Event::GainsRolledBack {
            tick: self.tick,
            rollback,
            run_id: self.run_id.filter(|_| self.mode() == ModeKind::Tracking),
        });
    }

    /// Telemetry when no controller tick ran: what is measured and commanded; the
    /// rest unknown.
    fn idle_sample(&self, r: &Readings) -> TelemetrySample {
        let nan = unknown_pose();
        let unknown = Legs::repeat(f64::NAN);
        let pose = |p: Option<Pose>| p.unwrap_or(nan);
        TelemetrySample {
            t_s: self.run_t0_s.map_or(r.now_s, |t0| r.now_s - t0),
            utc_unix_s: f64::NAN,
            hour_angle_rad: f64::NAN,
            ra_app_rad: f64::NAN,
            dec_app_rad: f64::NAN,
            feed_des: nan,
            feed_meas: nan,
            feed_true: pose(r.truth.map(|t| t.feed)),
            cabin_des: nan,
            cabin_meas: pose(self.last_cabin.map(|s| s.pose)),
            cabin_pred: nan,
            cabin_true: pose(r.truth.map(|t| t.cabin)),
            leg_cmd: self.leg_cmd,
            leg_act: r.legs,
            cable_cmd: self.cable_cmd.unwrap_or(unknown),
            kp: unknown,
            ki: unknown,
            kd: unknown,
            feed_pos_err_m: f64::NAN,
            feed_point_err_rad: f64::NAN,
            cabin_pos_err_m: f64::NAN,
            cabin_point_err_rad: f64::NAN,
            loop_late_s: 0.0,
        }
    }
}

#[cfg(test)]
mod tests;
