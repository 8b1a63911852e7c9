//! Drains the real-time loop's telemetry and event queues on a thread of its own, so
//! the loop never finds them full while the service runs, and keeps what the API
//! shows: the latest sample, the gains in force and the alarm list, which it feeds from
//! the loop's events and from the conditions it polls (queue drops, recorder failures).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use super::alarm_list::{AlarmList, Moment, Utc};
use super::events::EventBody;
use feedtrack_recorder::{Outcome, Recorder};
use feedtrack_rt::alarms::{self as catalogue, controller_alarm};
use feedtrack_rt::commands::{Event, ModeKind, RunOutcome};
use feedtrack_rt::{GainSet, RtHandle, RtSample};
use feedtrack_sim::metrics::{MetricsAccumulator, TickPoses};

/// The pump thread's SCHED_FIFO priority, when the loop has one.
pub const PUMP_PRIORITY: u8 = 50;

/// What the pump shares with the handlers.
#[derive(Default)]
pub struct Pumped {
    /// The newest telemetry sample.
    pub latest: Mutex<Option<RtSample>>,
    /// Telemetry samples taken off the queue.
    pub samples: AtomicU64,
    /// `Event::GainsChanged` seen, in the loop's order: `PUT /gains` answers once the
    /// pump has seen its own, so a read after the answer sees the change.
    pub gains_changes: tokio::sync::watch::Sender<u64>,
    alarms: Mutex<AlarmList>,
    stop: AtomicBool,
}

impl Pumped {
    /// The alarm list (held briefly: the pump takes it every few milliseconds).
    pub fn alarms(&self) -> MutexGuard<'_, AlarmList> {
        self.alarms.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Sends the alarm list's changes since the last call to every stream client: one
/// `alarm` event per changed alarm, an `alarm_state` event when the overall state moved.
pub(super) fn publish_alarm_changes(list: &mut AlarmList, stream: &super::stream::StreamSender) {
    let (changes, overall) = list.take_changes();
    let alarm_state = list.overall().name();
    for alarm in changes {
        stream.send_event(EventBody::Alarm { alarm, alarm_state });
    }
    if let Some(o) = overall {
        stream.send_event(EventBody::AlarmState { state: o.name() });
    }
}

/// What the pump polls each round to raise the alarms no event announces.
#[derive(Default)]
struct Polled {
    telemetry_dropped: u64,
    events_dropped: u64,
    recorder_dropped: u64,
    recorder_failed: u64,
}

impl Polled {
    fn poll(&mut self, rt: &RtHandle, recorder: &Recorder, list: &mut AlarmList) {
        let c = rt.counters();
        let r = recorder.stats();
        let now = Instant::now();
        let at = Moment {
            utc: Utc(SystemTime::now()),
            tick: c.ticks,
        };
        let failed = r.chunks_failed + r.events_failed;
        let rose = |last: &mut u64, v: u64| std::mem::replace(last, v) < v;
        let telemetry = rose(&mut self.telemetry_dropped, c.telemetry_dropped);
        let events = rose(&mut self.events_dropped, c.events_dropped);
        let stored = rose(&mut self.recorder_dropped, r.samples_dropped);
        let write = rose(&mut self.recorder_failed, failed);
        let count = |n: u64, what: &str| Some(format!("{n} {what} so far"));
        list.condition(
            catalogue::TELEMETRY_DROPPED,
            telemetry,
            now,
            at,
            count(c.telemetry_dropped, "samples dropped"),
        );
        list.condition(
            catalogue::EVENTS_DROPPED,
            events,
            now,
            at,
            count(c.events_dropped, "events dropped"),
        );
        list.condition(
            catalogue::RECORDER_DROPPED,
            stored,
            now,
            at,
            count(r.samples_dropped, "samples not stored"),
        );
        list.condition(
            catalogue::RECORDER_WRITE_FAILED,
            write,
            now,
            at,
            r.last_error
                .map(|e| format!("{failed} writes failed; last: {e}")),
        );
        list.expire_shelves(now);
    }
}

/// The alarm list's part of one loop event.
fn alarm_of_event(list: &mut AlarmList, event: &Event) {
    let at = |tick: u64| Moment {
        utc: Utc(SystemTime::now()),
        tick,
    };
    match *event {
        Event::AlarmsRaised { tick, bits } | Event::AlarmsCleared { tick, bits } => {
            let raised = matches!(event, Event::AlarmsRaised { .. });
            for b in (0..16).filter(|b| bits & (1 << b) != 0) {
                let def = controller_alarm(b);
                if raised {
                    list.raise(def, at(tick), None);
                } else {
                    list.clear(def, at(tick));
                }
            }
        }
        Event::Faulted { tick, reason } => {
            list.raise(catalogue::FAULT, at(tick), Some(reason.to_string()));
        }
        Event::ModeChanged { tick, from, to } => {
            if to == ModeKind::EStopped {
                list.raise(
                    catalogue::ESTOP,
                    at(tick),
                    Some("the commands are frozen".into()),
                );
            }
            if from == ModeKind::EStopped {
                list.clear(catalogue::ESTOP, at(tick));
            }
            if from == ModeKind::Fault {
                list.clear(catalogue::FAULT, at(tick));
            }
        }
        Event::GainsRolledBack { tick, rollback, .. } => {
            list.pulse(
                catalogue::GAINS_ROLLED_BACK,
                at(tick),
                format!(
                    "{} of leg {} was {:.3} mm (threshold {:.3} mm) {:.2} s after the change: the previous gains are back",
                    rollback.measure.name(),
                    rollback.leg + 1,
                    rollback.value_m * 1e3,
                    rollback.threshold_m * 1e3,
                    rollback.after_s
                ),
            );
        }
        _ => {}
    }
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
        rt: &Arc<RtHandle>,
        stream: super::stream::StreamSender,
        recorder: Recorder,
        gains: Arc<Mutex<GainSet>>,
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
        let rt = rt.clone();
        let mut log = EventLog::new(recorder.clone(), runtime, rt.controller_config().period_s);
        // Where the loop got SCHED_FIFO, the pump gets it too, below the loop (80), a
        // node's plant thread (70) and the bus (60): a normal-priority world saturated for
        // seconds then delays only the recorder's task, whose channel holds 16 s, not
        // the drain of the loop's 4.1 s queue.
        let policy = feedtrack_rt::realtime_thread::RealtimePolicy {
            fifo_priority: rt.obtained().fifo.is_ok().then_some(PUMP_PRIORITY),
            cpu: feedtrack_rt::realtime_thread::CpuChoice::Any,
            spin_s: 0.0,
        };
        let thread = std::thread::Builder::new()
            .name("telemetry-pump".into())
            .spawn(move || {
                if policy.fifo_priority.is_some() {
                    feedtrack_rt::realtime_thread::configure_thread_named(
                        "telemetry pump thread",
                        &policy,
                    );
                }
                let mut metrics = MetricsAccumulator::default();
                let mut previous_prediction = None;
                let mut polled = Polled::default();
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
                    let mut alarms = s.alarms();
                    while let Ok(event) = events.pop() {
                        let before = *gains.lock().unwrap_or_else(|e| e.into_inner());
                        let body = EventBody::of(&event, &before);
                        stream.send_event(body.clone());
                        alarm_of_event(&mut alarms, &event);
                        // The gains in force follow the loop, a rollback included.
                        if let Event::GainsChanged { gains: g, .. }
                        | Event::GainsRolledBack {
                            rollback: feedtrack_rt::guard::Rollback { gains: g, .. },
                            ..
                        } = event
                        {
                            // The one writer of the gains in force, in the loop's order.
                            *gains.lock().unwrap_or_else(|e| e.into_inner()) = g;
                            if matches!(event, Event::GainsChanged { .. }) {
                                s.gains_changes.send_modify(|n| *n += 1);
                            }
                        }
                        // Each alarm change follows the event that made it.
                        publish_alarm_changes(&mut alarms, &stream);
                        log.record(&event, body, &mut metrics);
                        if matches!(event, Event::RunEnded { .. } | Event::RunStarted { .. }) {
                            previous_prediction = None;
                        }
                    }
                    polled.poll(&rt, &recorder, &mut alarms);
                    publish_alarm_changes(&mut alarms, &stream);
                    drop(alarms);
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
/// reach the stream.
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
    /// The end of the run in `closing`, written by [`EventLog::flush`].
    pending_end: Option<EventBody>,
}

impl EventLog {
    pub(super) fn new(recorder: Recorder, runtime: tokio::runtime::Handle, period_s: f64) -> Self {
        EventLog {
            recorder,
            runtime,
            period_s,
            run: None,
            ended: None,
            closing: None,
            pending_end: None,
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

    /// Stores `body` in the log of the run its tick belongs to, if any.
    fn append(&self, body: EventBody) {
        let Some(tick) = body.tick() else { return };
        let Some((run, start)) = self.run_at(tick) else {
            return;
        };
        let event = body.stored(Some(tick.saturating_sub(start) as f64 * self.period_s));
        if !self.recorder.append_event_blocking(run as i64, event) {
            tracing::warn!(run, "the recorder has stopped: an event of the run is lost");
        }
    }

    /// Records `event`, whose body is `body`; `metrics` are the running run's, reset at
    /// its start.
    pub(super) fn record(
        &mut self,
        event: &Event,
        body: EventBody,
        metrics: &mut MetricsAccumulator,
    ) {
        match *event {
            Event::RunStarted { tick, run_id } => {
                self.flush();
                *metrics = MetricsAccumulator::default();
                self.run = Some((run_id, tick));
                self.append(body);
            }
            Event::RunEnded {
                tick,
                run_id,
                outcome,
            } => {
                let stored = match outcome {
                    RunOutcome::Completed => Outcome::Completed,
                    RunOutcome::Stopped | RunOutcome::EStopped => Outcome::Stopped,
                    RunOutcome::Faulted(_) => Outcome::Faulted,
                };
                let start = self.run.map_or(tick, |(_, s)| s);
                self.run = None;
                self.ended = Some((run_id, start, tick));
                let summary = serde_json::to_value(metrics.metrics()).unwrap_or_default();
                // The outcome's own event comes last among this tick's: see `flush`.
                self.closing = Some((run_id, stored, summary));
                self.pending_end = Some(body);
            }
            _ => self.append(body),
        }
    }

    /// Writes a run's end and closes the run, once the events of its last tick are in.
    pub(super) fn flush(&mut self) {
        if let Some(end) = self.pending_end.take() {
            self.append(end);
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
