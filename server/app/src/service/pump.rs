//! Drains the real-time loop's telemetry and event queues on a thread of its own, so
//! the loop never finds them full while the service runs, and keeps what the API
//! shows: the latest sample and the recent events.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::rt::commands::Event;
use crate::rt::{RtHandle, RtSample};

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
    pub fn start(rt: &RtHandle, stream: super::stream::StreamSender) -> anyhow::Result<Pump> {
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
                while !s.stop.load(Ordering::Relaxed) {
                    let mut newest = None;
                    let mut n = 0;
                    while let Ok(sample) = telemetry.pop() {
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
