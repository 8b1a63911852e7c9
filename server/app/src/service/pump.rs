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
        let thread = std::thread::Builder::new()
            .name("telemetry-pump".into())
            .spawn(move || {
                let mut metrics = MetricsAccumulator::default();
                let mut previous_prediction = None;
                while !s.stop.load(Ordering::Relaxed) {
                    let mut newest = None;
                    let mut n = 0;
                    while let Ok(sample) = telemetry.pop() {
                        if let Some(run) = sample.run_id {
                            // A full recorder queue counts the drop itself.
                            recorder.try_append(run as i64, &sample.sample);
                            let t = &sample.sample;
                            metrics.add(&TickPoses {
                                feed_des: &t.feed_des,
                                feed_true: &t.feed_true,
                                feed_meas: &t.feed_meas,
                                cabin_des: &t.cabin_des,
                                cabin_true: &t.cabin_true,
                                previous_prediction: previous_prediction.as_ref(),
                            });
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
                        record_event(&recorder, &runtime, &event, &mut metrics);
                        if matches!(event, Event::RunEnded { .. } | Event::RunStarted { .. }) {
                            previous_prediction = None;
                        }
                        if recent.len() == RECENT_EVENTS {
                            recent.pop_front();
                        }
                        recent.push_back(event);
                    }
                    drop(recent);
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

/// Stores what an event means for its run, and closes a run that ended.
fn record_event(
    recorder: &Recorder,
    runtime: &tokio::runtime::Handle,
    event: &Event,
    metrics: &mut MetricsAccumulator,
) {
    let Some(run) = run_of(event) else {
        return;
    };
    let run = run as i64;
    let (kind, severity, message) = match event {
        Event::RunStarted { .. } => {
            *metrics = MetricsAccumulator::default();
            ("run", Severity::Info, "run started".to_string())
        }
        Event::RunEnded { outcome, .. } => {
            let (stored, message) = match outcome {
                RunOutcome::Completed => (Outcome::Completed, "run completed".to_string()),
                RunOutcome::Stopped => (Outcome::Stopped, "run stopped".to_string()),
                RunOutcome::EStopped => (Outcome::Stopped, "run ended by E-stop".to_string()),
                RunOutcome::Faulted(r) => (Outcome::Faulted, format!("run faulted: {r}")),
            };
            let summary = serde_json::to_value(metrics.metrics()).unwrap_or_default();
            let recorder = recorder.clone();
            let event = NewEvent {
                t_s: None,
                kind: "run".into(),
                severity: if stored == Outcome::Faulted {
                    Severity::Fault
                } else {
                    Severity::Info
                },
                message,
                details: serde_json::json!({}),
            };
            runtime.spawn(async move {
                let _ = recorder.append_event(run, event).await;
                if let Err(e) = recorder.finish_run(run, stored, summary).await {
                    tracing::error!("closing run {run}: {e}");
                }
            });
            return;
        }
        _ => return,
    };
    let recorder = recorder.clone();
    let event = NewEvent {
        t_s: None,
        kind: kind.into(),
        severity,
        message,
        details: serde_json::json!({}),
    };
    runtime.spawn(async move {
        let _ = recorder.append_event(run, event).await;
    });
}

fn run_of(event: &Event) -> Option<u64> {
    match event {
        Event::RunStarted { run_id, .. } | Event::RunEnded { run_id, .. } => Some(*run_id),
        _ => None,
    }
}
