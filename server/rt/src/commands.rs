//! What crosses the queues between the real-time loop and the rest of the program:
//! commands in, replies and events out. Every type here is plain data with no heap, so
//! moving one through a queue on the real-time thread neither allocates nor frees.

use feedtrack_control::Legs;
use feedtrack_control::cable_robot::Wrench;
use feedtrack_control::conditions::Fault;
use feedtrack_control::controller::{Controller, ControllerConfig, TuningError};
use feedtrack_control::stewart::Stewart;
use feedtrack_control::trajectory::Track;

use feedtrack_plant::faults::{FaultError, FaultKind};

use crate::drivers::LinkLoss;
use crate::gain_set::GainSet;
use feedtrack_control::preflight;

/// Mode of the loop as a small number, for atomics, telemetry and the API.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ModeKind {
    /// Holding still, ready for an observation.
    Idle = 0,
    /// Following a run's track (including its approach and settling).
    Tracking = 1,
    /// A controlled ramp of the platform back to home; then idle.
    Stopping = 2,
    /// A latched fault; a controlled stop runs, then the machine holds until a reset.
    Fault = 3,
    /// Commands frozen; only a reset leaves.
    EStopped = 4,
}

impl ModeKind {
    /// The API name.
    pub fn name(self) -> &'static str {
        match self {
            ModeKind::Idle => "idle",
            ModeKind::Tracking => "tracking",
            ModeKind::Stopping => "stopping",
            ModeKind::Fault => "fault",
            ModeKind::EStopped => "estopped",
        }
    }

    /// The mode of a number from [`ModeKind`]'s `repr`, if it is one.
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => ModeKind::Idle,
            1 => ModeKind::Tracking,
            2 => ModeKind::Stopping,
            3 => ModeKind::Fault,
            4 => ModeKind::EStopped,
            _ => return None,
        })
    }
}

impl std::fmt::Display for ModeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why the loop latched a fault.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FaultReason {
    /// The controller refused to go on.
    #[error("controller: {0}")]
    Controller(Fault),
    /// A device on the network fell silent during a track.
    #[error("device link: {0}")]
    DeviceLink(LinkLoss),
}

/// An observation ready to run: preflighted, with its controller built off the
/// real-time thread (construction allocates; the tick does not).
#[derive(Debug, Clone)]
pub struct StartRequest {
    /// The run's identifier, chosen by the caller (the recorder's row id).
    pub run_id: u64,
    /// The controller for the run's track.
    pub controller: Controller,
    /// The leg commands the controller was built from, m: the loop refuses the start
    /// when its held commands have moved since (the controller's shaper starts there).
    pub initial_legs: Legs,
    /// Unstretched cable lengths at the track's start, m (the controller's own first
    /// command): the approach ramps the winches there before settling.
    pub start_cables_m: Legs,
    /// Fastest cable speed of the approach, m/s.
    pub approach_speed_m_s: f64,
    /// Time the controller runs at the track's start before its clock starts, s.
    pub settle_s: f64,
}

/// Cable speed of the approach to a track's start, m/s: a fraction of the winches'
/// 0.70 m/s, so the cabin arrives with little swing for the platform to take up.
pub const DEFAULT_APPROACH_SPEED_M_S: f64 = 0.05;

impl StartRequest {
    /// Preflights `track` (cable workspace and winch speed at `max_cable_speed_m_s`)
    /// and builds its controller with the legs at `legs` (m). Runs off the real-time
    /// thread; allocates.
    pub fn prepare(
        run_id: u64,
        config: ControllerConfig,
        track: Track,
        legs: Legs,
        max_cable_speed_m_s: f64,
        settle_s: f64,
    ) -> anyhow::Result<Self> {
        if !(settle_s.is_finite() && settle_s >= 0.0) {
            anyhow::bail!("settle time must be a non-negative number of seconds, got {settle_s}");
        }
        preflight::check(&track, &config, max_cable_speed_m_s)?;
        let stewart = Stewart::new(&config.stewart);
        let start = track.nominal_cabin_pose_at(0.0, &stewart.home);
        let start_cables_m = if config.sag_compensation {
            config
                .cables
                .sag_compensated(&start, &Wrench::zeros(), None)
                .map_err(|e| anyhow::anyhow!("cable statics at the start: {e}"))?
                .unstretched_m
        } else {
            config.cables.straight_lengths(&start)
        };
        let controller = Controller::new(config, track, &legs)
            .map_err(|e| anyhow::anyhow!("controller: {e}"))?;
        Ok(StartRequest {
            run_id,
            controller,
            initial_legs: legs,
            start_cables_m,
            approach_speed_m_s: DEFAULT_APPROACH_SPEED_M_S,
            settle_s,
        })
    }
}

/// Where events go. The loop's sink pushes into a bounded queue and counts drops.
pub trait EventSink {
    /// Takes one event; must not block or allocate.
    fn emit(&mut self, event: Event);
}

impl EventSink for Vec<Event> {
    fn emit(&mut self, event: Event) {
        self.push(event);
    }
}

/// When an injected fault starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultStart {
    /// At the tick that handles the command.
    Now,
    /// At this track time of the current run, s.
    TrackTime(f64),
    /// At this loop time, s (a profile's faults, scheduled at start-up).
    LoopTime(f64),
}

/// A fault for the simulated devices, as the loop receives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultRequest {
    /// What goes wrong.
    pub kind: FaultKind,
    /// From when.
    pub start: FaultStart,
    /// For how long, s.
    pub duration_s: f64,
}

/// A command for the loop.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // Inline on purpose: no box to free on the RT thread.
pub enum Command {
    /// Start an observation (from idle only).
    Start(StartRequest),
    /// Controlled stop of the run.
    Stop,
    /// Freeze every command now.
    EStop,
    /// Leave a latched fault or an E-stop.
    Reset,
    /// Change every tuned value at the next tick boundary, together: the drives'
    /// executive filters in any mode; while tracking also the run's supervisor (its
    /// adapted gains and integrators are kept, clamped into the new limits) and its
    /// differentiators (their state kept).
    SetGains(GainSet),
    /// Switch the supervisor on or off, keeping its gains.
    SetSupervisorEnabled(bool),
    /// Stop in a controlled way if tracking, then end the loop.
    Shutdown,
    /// Schedule a fault in the simulated devices (refused on hardware).
    InjectFault(FaultRequest),
    /// Remove every injected fault.
    ClearFaults,
}

impl Command {
    /// The command's kind, for replies and events.
    pub fn kind(&self) -> CommandKind {
        match self {
            Command::Start(_) => CommandKind::Start,
            Command::Stop => CommandKind::Stop,
            Command::EStop => CommandKind::EStop,
            Command::Reset => CommandKind::Reset,
            Command::SetGains(_) => CommandKind::SetGains,
            Command::SetSupervisorEnabled(_) => CommandKind::SetSupervisorEnabled,
            Command::Shutdown => CommandKind::Shutdown,
            Command::InjectFault(_) => CommandKind::InjectFault,
            Command::ClearFaults => CommandKind::ClearFaults,
        }
    }
}

/// A command without its payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CommandKind {
    /// [`Command::Start`].
    Start,
    /// [`Command::Stop`].
    Stop,
    /// [`Command::EStop`].
    EStop,
    /// [`Command::Reset`].
    Reset,
    /// [`Command::SetGains`].
    SetGains,
    /// [`Command::SetSupervisorEnabled`].
    SetSupervisorEnabled,
    /// [`Command::Shutdown`].
    Shutdown,
    /// [`Command::InjectFault`].
    InjectFault,
    /// [`Command::ClearFaults`].
    ClearFaults,
}

impl CommandKind {
    /// The name in events and the run's log.
    pub fn name(self) -> &'static str {
        match self {
            CommandKind::Start => "start",
            CommandKind::Stop => "stop",
            CommandKind::EStop => "estop",
            CommandKind::Reset => "fault_reset",
            CommandKind::SetGains => "set_gains",
            CommandKind::SetSupervisorEnabled => "set_supervisor_enabled",
            CommandKind::Shutdown => "shutdown",
            CommandKind::InjectFault => "inject_fault",
            CommandKind::ClearFaults => "clear_faults",
        }
    }
}

/// A command with the number its reply will carry.
#[derive(Debug, Clone)]
pub struct Request {
    /// Chosen by the sender, echoed in the reply.
    pub id: u64,
    /// The command.
    pub command: Command,
}

/// Why a command was refused. Nothing changed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Refusal {
    /// Only an idle machine starts a run.
    #[error("start while {mode}")]
    NotIdle {
        /// The mode at the time.
        mode: ModeKind,
    },
    /// The command acts on a run and there is none.
    #[error("no run to act on while {mode}")]
    NotTracking {
        /// The mode at the time.
        mode: ModeKind,
    },
    /// The held leg commands moved since the start was prepared.
    #[error("legs moved {moved_m:.6} m since the start was prepared")]
    LegsMoved {
        /// Largest difference, m.
        moved_m: f64,
    },
    /// No fresh cabin measurement: the run would fault at once.
    #[error("no fresh cabin measurement")]
    TrackerStale,
    /// A device on the network is silent: the run would fault at once.
    #[error("device link: {0}")]
    LinkLost(LinkLoss),
    /// Reset while nothing is latched.
    #[error("nothing to reset while {mode}")]
    NothingToReset {
        /// The mode at the time.
        mode: ModeKind,
    },
    /// The controlled stop after the fault is still running.
    #[error("the controlled stop is still running")]
    StopInProgress,
    /// The fault's cause is still there.
    #[error("the cause persists: {0}")]
    CausePersists(FaultReason),
    /// The supervisor or the differentiators refused the configuration.
    #[error("gains: {0}")]
    InvalidGains(TuningError),
    /// The loop is shutting down.
    #[error("shutting down")]
    ShuttingDown,
    /// Faults are injected only into simulated devices.
    #[error("the hardware is not simulated")]
    NotSimulated,
    /// A fault at a track time needs a run whose clock is known.
    #[error("no run: a fault at a track time needs one")]
    NoRunClock,
    /// The simulator refused the fault (a full table or a parameter out of range).
    #[error("{0}")]
    Fault(FaultError),
}

/// The outcome of one command.
pub type CommandResult = Result<(), Refusal>;

/// The answer to one [`Request`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reply {
    /// The request's id.
    pub id: u64,
    /// What it was.
    pub kind: CommandKind,
    /// Accepted, or refused with the reason.
    pub result: CommandResult,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunOutcome {
    /// The whole track was followed.
    Completed,
    /// An operator (or a shutdown) stopped it.
    Stopped,
    /// A fault stopped it.
    Faulted(FaultReason),
    /// An E-stop froze it.
    EStopped,
}

/// Something that happened in the loop, with the tick it happened at.
#[derive(Debug, Clone, Copy, PartialEq)]
// Gains travel inline (about 0.6 kB): the queue is preallocated, nothing to free.
#[allow(clippy::large_enum_variant)]
pub enum Event {
    /// The mode changed.
    ModeChanged {
        /// Loop tick.
        tick: u64,
        /// Before.
        from: ModeKind,
        /// After.
        to: ModeKind,
    },
    /// A fault was latched.
    Faulted {
        /// Loop tick.
        tick: u64,
        /// Why.
        reason: FaultReason,
    },
    /// Alarms present for their raise delay (bits of
    /// `feedtrack_control::conditions::Alarms`).
    AlarmsRaised {
        /// Loop tick.
        tick: u64,
        /// The new bits.
        bits: u16,
    },
    /// Alarms absent for their clear hold ([`super::alarms::AlarmDef::clear_hold_s`]).
    AlarmsCleared {
        /// Loop tick.
        tick: u64,
        /// The cleared bits.
        bits: u16,
    },
    /// A command was handled.
    Command {
        /// Loop tick.
        tick: u64,
        /// The reply sent.
        reply: Reply,
    },
    /// A [`Command::SetGains`] took effect at the boundary before this tick.
    GainsChanged {
        /// Loop tick.
        tick: u64,
        /// The gains in force from this tick on.
        gains: GainSet,
        /// The run whose controller took them too (`None`: only the drives did).
        run_id: Option<u64>,
    },
    /// The gain guard put the previous gains back at the boundary before this tick
    /// (drives, and the run's controller while tracking).
    GainsRolledBack {
        /// Loop tick.
        tick: u64,
        /// The gains put back and why.
        rollback: super::guard::Rollback,
        /// The run whose controller took them too.
        run_id: Option<u64>,
    },
    /// A run began (its approach to the track's start).
    RunStarted {
        /// Loop tick.
        tick: u64,
        /// The run.
        run_id: u64,
    },
    /// A run ended and its controlled stop, if any, finished.
    RunEnded {
        /// Loop tick.
        tick: u64,
        /// The run.
        run_id: u64,
        /// How.
        outcome: RunOutcome,
    },
}
