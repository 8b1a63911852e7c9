//! Drains the real-time loop's telemetry and event queues on a thread of its own, so
//! the loop never finds them full while the service runs, and keeps what the API
//! shows: the latest sample and the recent events.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::recorder::{NewEvent, Outcome, Recorder, Severity};
use crate::rt::commands::{Event, RunOutcome};
use crate::rt::{RtHandle, RtSample};
use crate::sim::metrics::{MetricsAccumulator, TickPoses};

/// Events kept for `GET /status` and new stream clients.
const RECENT_EVENTS: usize = 256;

/// What the pump shares with the handlers.
#[derive(Default)]
pub struct Pumped {
    /// The newest telemetry sample.
    pub latest: Mutex<Option<RtSample>>,
    /// The newest events, oldest first.
    pub events: Mutex<VecDeque<Event>>,
    /// Telemetry samples taken off the queue.
    pub samples: AtomicU64,
    stop: AtomicBool,
}

/// The pump thread.
pub struct Pump {
    /// The shared state.
    pub shared: Arc<Pumped>,
    thread: Option<JoinHandle<()>>,
}

impl Pump {
    /// Starts draining `rt`'s queues.
    pub fn start(
        rt: &RtHandle,
        stream: super::stream::StreamSender,
        recorder: Recorder,
        runtime: tokio::runtime::Handle,
    ) -> anyhow::Result<Pump> {
        let mut telemetry = rt
            .take_telemetry()
            .ok_or_else(|| anyhow::anyhow!("the loop's telemetry is already taken"))?;
        let mut events = rt
            .take_events()
            .ok_or_else(|| anyhow::anyhow!("the loop's events are already taken"))?;
        let shared = Arc::new(Pumped::default());
        let s = shared.clone();
        let mut log = EventLog::new(
            recorder.clone(),
            runtime,
            rt.controller_config().period_s,
            rt.initial_gains(),
        );
        let thread = std::thread::Builder::new()
            .name("telemetry-pump".into())
            .spawn(move || {
                let mut metrics = MetricsAccumulator::default();
                let mut previous_prediction = None;
                loop {
                    // One last drain after the stop, so the loop's final events (a run
                    // closed by the shutdown) are recorded.
                    let stopping = s.stop.load(Ordering::Relaxed);
                    let mut newest = None;
                    let mut n = 0;
                    while let Ok(sample) = telemetry.pop() {
                        if let Some(run) = sample.run_id {
                            // A full recorder queue counts the drop itself.
                            recorder.try_append(run as i64, &sample.sample);
                            let t = &sample.sample;
                            // The summary covers the track itself, as a batch run's
                            // does: not the approach, the settling or the stop.
                            if t.t_s >= 0.0 && t.hour_angle_rad.is_finite() {
                                metrics.add(&TickPoses {
                                    feed_des: &t.feed_des,
                                    feed_true: &t.feed_true,
                                    feed_meas: &t.feed_meas,
                                    cabin_des: &t.cabin_des,
                                    cabin_true: &t.cabin_true,
                                    previous_prediction: previous_prediction.as_ref(),
                                });
                            }
                            previous_prediction = Some(t.cabin_pred);
                        }
                        newest = Some(sample);
                        n += 1;
                    }
                    if let Some(sample) = newest {
                        *s.latest.lock().expect("no panic holds the lock") = Some(sample);
                        s.samples.fetch_add(n, Ordering::Relaxed);
                    }
                    let mut recent = s.events.lock().expect("no panic holds the lock");
                    while let Ok(event) = events.pop() {
                        // No client listening is not an error.
                        let _ = stream.send(super::stream::event_message(&event).into());
                        log.record(&event, &mut metrics);
                        if matches!(event, Event::RunEnded { .. } | Event::RunStarted { .. }) {
                            previous_prediction = None;
                        }
                        if recent.len() == RECENT_EVENTS {
                            recent.pop_front();
                        }
                        recent.push_back(event);
                    }
                    drop(recent);
                    log.flush();
                    if stopping {
                        break;
                    }
                    // 4 ms: the 4096-sample queue holds 4 s at 1 kHz, far more than this.
                    std::thread::sleep(Duration::from_millis(4));
                }
            })?;
        Ok(Pump {
            shared,
            thread: Some(thread),
        })
    }
}

impl Drop for Pump {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Turns the loop's events into the current run's event log: every command with its
/// result, every gain change with its old and new values, alarms raised and cleared,
/// faults, mode changes, and the run's start and end (which closes it). Events outside
/// a run (commands while idle, say) are not stored: the log belongs to runs; they still
/// reach the stream and `GET /status`'s recent events.
///
/// Every write goes through the recorder's one channel from this thread, so the log's
/// order is the loop's. A run's end is written after the other events of the same
/// tick (an E-stop's command comes after the run it ended), then the run is closed.
pub(super) struct EventLog {
    recorder: Recorder,
    runtime: tokio::runtime::Handle,
    period_s: f64,
    /// The run now and the tick it started at.
    run: Option<(u64, u64)>,
    /// The run that ended last: its id, start tick, end tick.
    ended: Option<(u64, u64, u64)>,
    /// A run ended during this drain: closed by [`EventLog::flush`].
    closing: Option<(u64, Outcome, serde_json::Value)>,
    /// The end of the run in `closing`: tick, severity, message, outcome.
    pending_end: Option<(u64, Severity, String, String)>,
    /// The gains in force, for the old values of a change.
    gains: crate::rt::GainSet,
}

impl EventLog {
    pub(super) fn new(
        recorder: Recorder,
        runtime: tokio::runtime::Handle,
        period_s: f64,
        gains: crate::rt::GainSet,
    ) -> Self {
        EventLog {
            recorder,
            runtime,
            period_s,
            run: None,
            ended: None,
            closing: None,
            pending_end: None,
            gains,
        }
    }

    /// The run an event of `tick` belongs to, and its start tick.
    fn run_at(&self, tick: u64) -> Option<(u64, u64)> {
        match (self.run, self.ended) {
            (Some(r), _) => Some(r),
            (None, Some((id, start, end))) if tick <= end => Some((id, start)),
            _ => None,
        }
    }

    fn append(
        &self,
        tick: u64,
        kind: &str,
        severity: Severity,
        message: String,
        details: serde_json::Value,
    ) {
        let Some((run, start)) = self.run_at(tick) else {
            return;
        };
        let mut details = details;
        if let Some(map) = details.as_object_mut() {
            map.insert("tick".into(), tick.into());
        }
        let event = NewEvent {
            t_s: Some(tick.saturating_sub(start) as f64 * self.period_s),
            kind: kind.into(),
            severity,
            message,
            details,
        };
        if !self.recorder.append_event_blocking(run as i64, event) {
            tracing::warn!(run, "the recorder has stopped: an event of the run is lost");
        }
    }

    /// Records `event`; `metrics` are the running run's, reset at its start.
    pub(super) fn record(&mut self, event: &Event, metrics: &mut MetricsAccumulator) {
        use serde_json::json;
        match *event {
            Event::RunStarted { tick, run_id } => {
                self.flush();
                *metrics = MetricsAccumulator::default();
                self.run = Some((run_id, tick));
                self.append(
                    tick,
                    "run",
                    Severity::Info,
                    "run started".into(),
                    json!({"run_id": run_id}),
                );
            }
            Event::RunEnded {
                tick,
                run_id,
                outcome,
            } => {
                let (stored, message) = match outcome {
                    RunOutcome::Completed => (Outcome::Completed, "run completed".to_string()),
                    RunOutcome::Stopped => (Outcome::Stopped, "run stopped".to_string()),
                    RunOutcome::EStopped => (Outcome::Stopped, "run ended by E-stop".to_string()),
                    RunOutcome::Faulted(r) => (Outcome::Faulted, format!("run faulted: {r}")),
                };
                let start = self.run.map_or(tick, |(_, s)| s);
                self.run = None;
                self.ended = Some((run_id, start, tick));
                let summary = serde_json::to_value(metrics.metrics()).unwrap_or_default();
                // The outcome's own event comes last among this tick's: see `flush`.
                self.closing = Some((run_id, stored, summary));
                let severity = if stored == Outcome::Faulted {
                    Severity::Fault
                } else {
                    Severity::Info
                };
                self.pending_end = Some((tick, severity, message, format!("{outcome:?}")));
            }
            Event::ModeChanged { tick, from, to } => self.append(
                tick,
                "mode",
                Severity::Info,
                format!("{from} → {to}"),
                json!({"from": from.name(), "to": to.name()}),
            ),
            Event::Faulted { tick, reason } => self.append(
                tick,
                "fault",
                Severity::Fault,
                reason.to_string(),
                json!({"reason": reason.to_string()}),
            ),
            Event::AlarmsRaised { tick, bits } | Event::AlarmsCleared { tick, bits } => {
                let raised = matches!(event, Event::AlarmsRaised { .. });
                let names: Vec<&str> = crate::rt::mode::alarms_from_bits(bits)
                    .map(|(n, _)| n)
                    .collect();
                self.append(
                    tick,
                    "alarm",
                    if raised { Severity::Alarm } else { Severity::Info },
                    format!("{} {}", if raised { "raised:" } else { "cleared:" }, names.join(", ")),
                    json!({"state": if raised { "raised" } else { "cleared" }, "bits": bits, "alarms": names}),
                );
            }
            Event::Command { tick, reply } => {
                let name = reply.kind.name();
                let (severity, result, reason) = match reply.result {
                    Ok(()) => (Severity::Info, "accepted", None),
                    Err(r) => (Severity::Warning, "refused", Some(r.to_string())),
                };
                let message = match &reason {
                    None => format!("{name}: accepted"),
                    Some(r) => format!("{name}: refused, {r}"),
                };
                self.append(
                    tick,
                    "command",
                    severity,
                    message,
                    json!({"command": name, "result": result, "reason": reason}),
                );
            }
            Event::GainsChanged {
                tick,
                gains,
                run_id,
            } => {
                let old = super::gains_api::gains_json(&self.gains);
                let new = super::gains_api::gains_json(&gains);
                self.gains = gains;
                self.append(
                    tick,
                    "gains",
                    Severity::Info,
                    if run_id.is_some() {
                        "gains changed (the run's controller and the drives)".into()
                    } else {
                        "gains changed (the drives)".into()
                    },
                    json!({"old": old, "new": new}),
                );
            }
        }
    }

    /// Writes a run's end and closes the run, once the events of its last tick are in.
    pub(super) fn flush(&mut self) {
        if let Some((tick, severity, message, outcome)) = self.pending_end.take() {
            self.append(
                tick,
                "run",
                severity,
                message,
                serde_json::json!({"outcome": outcome}),
            );
        }
        if let Some((run, outcome, summary)) = self.closing.take() {
            let answer = self
                .recorder
                .finish_run_blocking(run as i64, outcome, summary);
            self.runtime.spawn(async move {
                match answer.await {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => tracing::error!("closing run {run}: {e}"),
                    Err(_) => tracing::error!("closing run {run}: the recorder has stopped"),
                }
            });
        }
    }
}
