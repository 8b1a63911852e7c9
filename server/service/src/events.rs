//! The service's events as one type: what the stream sends as an `event` message, what a
//! run's event log stores (its `kind` and `details`), and what the OpenAPI document
//! publishes as `EventBody`. Each event is written as JSON here and nowhere else. Two
//! kinds are the service's own and only stored: `alarm_handled`, and the `command`
//! `save_gains` (without a tick); `alarm` and `alarm_state` are only streamed. The
//! `schedule_*` kinds are the schedule's: streamed, and `schedule_started` stored in the
//! log of the run it started (the schedule's table keeps the rest).

use serde::Serialize;
use utoipa::ToSchema;

use super::alarm_list::AlarmView;
use super::gain_settings::GainsSettings;
use feedtrack_recorder::{NewEvent, Severity};
use feedtrack_rt::GainSet;
use feedtrack_rt::alarms::controller_alarm;
use feedtrack_rt::commands::{Event, RunOutcome};

/// One event, tagged by its `kind`. `tick` is the loop's tick it happened at. A field that
/// may be `null` is sent all the same (so `required`), except `profile_file` and `gains`,
/// which only a `save_gains` command has.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventBody {
    /// The loop's mode changed.
    ModeChanged {
        tick: u64,
        /// The mode left: idle, tracking, stopping, fault or estopped.
        from: &'static str,
        /// The mode entered.
        to: &'static str,
    },
    /// A fault latched.
    Faulted { tick: u64, reason: String },
    /// Controller alarms came up.
    AlarmsRaised {
        tick: u64,
        /// The controller's alarm bits that rose.
        bits: u16,
        /// Their ids (`docs/ALARMS.md`).
        alarms: Vec<&'static str>,
    },
    /// Controller alarms went away.
    AlarmsCleared {
        tick: u64,
        /// The controller's alarm bits that fell.
        bits: u16,
        /// Their ids.
        alarms: Vec<&'static str>,
    },
    /// A command reached the loop (or, with no tick, the service: `save_gains`).
    Command {
        #[schema(required = true)]
        tick: Option<u64>,
        /// start, stop, estop, fault_reset, set_gains, save_gains, …
        command: &'static str,
        result: CommandResult,
        /// Why it was refused.
        #[schema(required = true)]
        reason: Option<String>,
        /// The profile file written (`save_gains` only).
        #[serde(skip_serializing_if = "Option::is_none")]
        profile_file: Option<String>,
        /// The gains written to it (`save_gains` only).
        #[serde(skip_serializing_if = "Option::is_none")]
        gains: Option<GainsSettings>,
    },
    /// The gains in force changed at one tick.
    GainsChanged {
        tick: u64,
        /// The run whose controller took them; none: only the drives.
        #[schema(required = true)]
        run_id: Option<u64>,
        old: GainsSettings,
        new: GainsSettings,
    },
    /// The gain guard put the previous gains back.
    GainsRolledBack {
        tick: u64,
        #[schema(required = true)]
        run_id: Option<u64>,
        /// tracking_error_rms or oscillation_rms.
        measure: &'static str,
        value_mm: f64,
        threshold_mm: f64,
        /// The leg (1–6) it was largest on.
        leg: usize,
        /// Seconds after the change.
        after_s: f64,
        /// The gains rolled back from.
        old: GainsSettings,
        /// The gains put back.
        new: GainsSettings,
    },
    /// A run began.
    RunStarted { tick: u64, run_id: u64 },
    /// A run ended.
    RunEnded {
        tick: u64,
        run_id: u64,
        outcome: RunEnd,
        /// A fault's reason.
        #[schema(required = true)]
        reason: Option<String>,
    },
    /// An alarm of the list changed (the stream; `GET /alarms` has the list).
    Alarm {
        alarm: AlarmView,
        /// The list's overall state after the change.
        alarm_state: &'static str,
    },
    /// The alarm list's overall state changed.
    AlarmState { state: &'static str },
    /// An operator acknowledged or shelved an alarm.
    AlarmHandled {
        tick: u64,
        /// acknowledged, shelved or unshelved.
        state: &'static str,
        /// The alarm's id.
        alarm: &'static str,
        /// Who did it, when the service knows.
        #[schema(required = true)]
        by: Option<String>,
        /// Until when it is shelved (UTC, RFC 3339).
        #[schema(value_type = Option<String>, required = true)]
        shelved_until: Option<super::alarm_list::Utc>,
        /// Who acknowledged it last, when the service knows.
        #[schema(required = true)]
        acked_by: Option<String>,
    },
    /// The schedule started an entry's observation.
    ScheduleStarted {
        /// The entry (`GET /schedule`).
        entry_id: i64,
        /// Its run.
        run_id: u64,
    },
    /// The schedule skipped an entry: it was not observed.
    ScheduleSkipped { entry_id: i64, reason: String },
    /// The schedule paused: no entry begins until an operator resumes it.
    SchedulePaused { reason: String },
    /// The schedule resumed.
    ScheduleResumed {
        /// Who resumed it, when the service knows.
        #[schema(required = true)]
        by: Option<String>,
    },
    /// An entry was added, replaced or removed.
    ScheduleChanged {
        entry_id: i64,
        /// added, replaced or removed.
        change: &'static str,
    },
}

/// What came of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CommandResult {
    Accepted,
    Refused,
}

/// How a run ended, as the runs list names it (an E-stop's own kept apart).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunEnd {
    Completed,
    Stopped,
    Estopped,
    Faulted,
}

impl EventBody {
    /// The body of a loop event; `gains_before` is the gains in force before it (the
    /// old side of a change or a rollback).
    pub fn of(event: &Event, gains_before: &GainSet) -> Self {
        let settings = GainsSettings::of;
        match *event {
            Event::ModeChanged { tick, from, to } => EventBody::ModeChanged {
                tick,
                from: from.name(),
                to: to.name(),
            },
            Event::Faulted { tick, reason } => EventBody::Faulted {
                tick,
                reason: reason.to_string(),
            },
            Event::AlarmsRaised { tick, bits } => EventBody::AlarmsRaised {
                tick,
                bits,
                alarms: alarm_ids(bits),
            },
            Event::AlarmsCleared { tick, bits } => EventBody::AlarmsCleared {
                tick,
                bits,
                alarms: alarm_ids(bits),
            },
            Event::Command { tick, reply } => EventBody::Command {
                tick: Some(tick),
                command: reply.kind.name(),
                result: match reply.result {
                    Ok(()) => CommandResult::Accepted,
                    Err(_) => CommandResult::Refused,
                },
                reason: reply.result.err().map(|r| r.to_string()),
                profile_file: None,
                gains: None,
            },
            Event::GainsChanged {
                tick,
                gains,
                run_id,
            } => EventBody::GainsChanged {
                tick,
                run_id,
                old: settings(gains_before),
                new: settings(&gains),
            },
            Event::GainsRolledBack {
                tick,
                rollback,
                run_id,
            } => EventBody::GainsRolledBack {
                tick,
                run_id,
                measure: rollback.measure.name(),
                value_mm: rollback.value_m * 1e3,
                threshold_mm: rollback.threshold_m * 1e3,
                leg: rollback.leg + 1,
                after_s: rollback.after_s,
                old: settings(gains_before),
                new: settings(&rollback.gains),
            },
            Event::RunStarted { tick, run_id } => EventBody::RunStarted { tick, run_id },
            Event::RunEnded {
                tick,
                run_id,
                outcome,
            } => {
                let (outcome, reason) = match outcome {
                    RunOutcome::Completed => (RunEnd::Completed, None),
                    RunOutcome::Stopped => (RunEnd::Stopped, None),
                    RunOutcome::EStopped => (RunEnd::Estopped, None),
                    RunOutcome::Faulted(r) => (RunEnd::Faulted, Some(r.to_string())),
                };
                EventBody::RunEnded {
                    tick,
                    run_id,
                    outcome,
                    reason,
                }
            }
        }
    }

    /// The tick it happened at, when it has one.
    pub fn tick(&self) -> Option<u64> {
        match *self {
            EventBody::ModeChanged { tick, .. }
            | EventBody::Faulted { tick, .. }
            | EventBody::AlarmsRaised { tick, .. }
            | EventBody::AlarmsCleared { tick, .. }
            | EventBody::GainsChanged { tick, .. }
            | EventBody::GainsRolledBack { tick, .. }
            | EventBody::RunStarted { tick, .. }
            | EventBody::RunEnded { tick, .. }
            | EventBody::AlarmHandled { tick, .. } => Some(tick),
            EventBody::Command { tick, .. } => tick,
            EventBody::Alarm { .. }
            | EventBody::AlarmState { .. }
            | EventBody::ScheduleStarted { .. }
            | EventBody::ScheduleSkipped { .. }
            | EventBody::SchedulePaused { .. }
            | EventBody::ScheduleResumed { .. }
            | EventBody::ScheduleChanged { .. } => None,
        }
    }

    /// Its `kind`, as the JSON and the event log's column name it.
    pub fn kind(&self) -> &'static str {
        match self {
            EventBody::ModeChanged { .. } => "mode_changed",
            EventBody::Faulted { .. } => "faulted",
            EventBody::AlarmsRaised { .. } => "alarms_raised",
            EventBody::AlarmsCleared { .. } => "alarms_cleared",
            EventBody::Command { .. } => "command",
            EventBody::GainsChanged { .. } => "gains_changed",
            EventBody::GainsRolledBack { .. } => "gains_rolled_back",
            EventBody::RunStarted { .. } => "run_started",
            EventBody::RunEnded { .. } => "run_ended",
            EventBody::Alarm { .. } => "alarm",
            EventBody::AlarmState { .. } => "alarm_state",
            EventBody::AlarmHandled { .. } => "alarm_handled",
            EventBody::ScheduleStarted { .. } => "schedule_started",
            EventBody::ScheduleSkipped { .. } => "schedule_skipped",
            EventBody::SchedulePaused { .. } => "schedule_paused",
            EventBody::ScheduleResumed { .. } => "schedule_resumed",
            EventBody::ScheduleChanged { .. } => "schedule_changed",
        }
    }

    /// How much it matters in a run's event log.
    pub fn severity(&self) -> Severity {
        match self {
            EventBody::Faulted { .. } => Severity::Fault,
            EventBody::AlarmsRaised { .. } | EventBody::GainsRolledBack { .. } => Severity::Alarm,
            EventBody::ScheduleSkipped { .. } | EventBody::SchedulePaused { .. } => {
                Severity::Warning
            }
            EventBody::Command {
                result: CommandResult::Refused,
                ..
            } => Severity::Warning,
            EventBody::RunEnded {
                outcome: RunEnd::Faulted,
                ..
            } => Severity::Fault,
            _ => Severity::Info,
        }
    }

    /// One line for the operator.
    pub fn message(&self) -> String {
        match self {
            EventBody::ModeChanged { from, to, .. } => format!("{from} → {to}"),
            EventBody::Faulted { reason, .. } => reason.clone(),
            EventBody::AlarmsRaised { alarms, .. } => format!("raised: {}", alarms.join(", ")),
            EventBody::AlarmsCleared { alarms, .. } => {
                format!("cleared: {}", alarms.join(", "))
            }
            EventBody::Command {
                command,
                reason: None,
                ..
            } => format!("{command}: accepted"),
            EventBody::Command {
                command,
                reason: Some(r),
                ..
            } => format!("{command}: refused, {r}"),
            EventBody::GainsChanged {
                run_id: Some(_), ..
            } => "gains changed (the run's controller and the drives)".into(),
            EventBody::GainsChanged { run_id: None, .. } => "gains changed (the drives)".into(),
            EventBody::GainsRolledBack {
                measure,
                leg,
                value_mm,
                threshold_mm,
                ..
            } => format!(
                "gains rolled back: {measure} of leg {leg} was {value_mm:.3} mm, threshold {threshold_mm:.3} mm"
            ),
            EventBody::RunStarted { .. } => "run started".into(),
            EventBody::RunEnded {
                outcome, reason, ..
            } => match (outcome, reason) {
                (RunEnd::Completed, _) => "run completed".into(),
                (RunEnd::Stopped, _) => "run stopped".into(),
                (RunEnd::Estopped, _) => "run ended by E-stop".into(),
                (RunEnd::Faulted, r) => format!("run faulted: {}", r.as_deref().unwrap_or("")),
            },
            EventBody::Alarm { alarm, .. } => format!("{}: {}", alarm.id, alarm.state),
            EventBody::AlarmState { state } => format!("alarms: {state}"),
            EventBody::AlarmHandled { state, alarm, .. } => format!("{state}: {alarm}"),
            EventBody::ScheduleStarted { entry_id, run_id } => {
                format!("schedule entry {entry_id} started run {run_id}")
            }
            EventBody::ScheduleSkipped { entry_id, reason } => {
                format!("schedule entry {entry_id} skipped: {reason}")
            }
            EventBody::SchedulePaused { reason } => format!("schedule paused: {reason}"),
            EventBody::ScheduleResumed { .. } => "schedule resumed".into(),
            EventBody::ScheduleChanged { entry_id, change } => {
                format!("schedule entry {entry_id} {change}")
            }
        }
    }

    /// As JSON (serialising these types cannot fail: no map has non-string keys).
    pub fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("an event body serialises")
    }

    /// As a run's event log stores it, at run time `t_s` (`None`: not tied to a tick).
    pub fn stored(&self, t_s: Option<f64>) -> NewEvent {
        NewEvent {
            t_s,
            kind: self.kind().into(),
            severity: self.severity(),
            message: self.message(),
            details: self.json(),
        }
    }
}

/// The ids of the controller alarms in `bits`.
fn alarm_ids(bits: u16) -> Vec<&'static str> {
    (0..16)
        .filter(|b| bits & (1 << b) != 0)
        .map(|b| controller_alarm(b).id)
        .collect()
}
