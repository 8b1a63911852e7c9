//! The device bus on Zenoh: how a session is opened (multicast scouting off, explicit
//! endpoints: the console listens, each node connects to it), the key of every
//! stream, and the outbox, the one thread per process that publishes.
//!
//! A real-time thread never touches the session: it pushes bodies into the outbox's
//! bounded lock-free queue and the outbox thread stamps, encodes and publishes them.
//! What arrives is decoded on Zenoh's own threads and handed over the same way.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use zenoh::Wait;

use super::tls;
pub use super::topic::Topic;
use super::wire::{Body, Envelope, encode};
use feedtrack_profile::BusConfig;
use feedtrack_rt::realtime_thread::{CpuChoice, RealtimePolicy, configure_thread_named};
use feedtrack_rt::wall_clock::unix_ns;

/// Which end of the bus a process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Listens on the endpoint.
    Console,
    /// Connects to it (and keeps retrying while the console is away).
    Node,
}

/// Opens a Zenoh session: the console a router, each node a client of it (every
/// stream goes through the console, also one node's stream to another, such as a
/// bridged laser head); no multicast scouting and only the one configured endpoint, so
/// the layout is exactly the profile's.
///
/// The engine's threads (its transport, its receive callbacks) are started from a
/// thread at SCHED_FIFO `io_priority` where the OS permits, and inherit it: the bus is
/// part of the control loop, and under normal scheduling a busy computer delayed its
/// messages by up to 100 ms (docs/PERFORMANCE.md, "Device bus"). `None`: normal
/// scheduling.
pub fn open(
    config: &BusConfig,
    side: Side,
    io_priority: Option<u8>,
) -> anyhow::Result<zenoh::Session> {
    let endpoint = config.console_endpoint.clone();
    let config = config.clone();
    let (done, opened) = std::sync::mpsc::channel();
    let join = std::thread::Builder::new()
        .name("feedtrack-bus-open".into())
        .spawn(move || {
            configure_thread_named("device bus threads", &io_policy(io_priority));
            let _ = done.send(open_here(&config, side));
        })?;
    // A node's session opens once it reaches the console, which it keeps trying: say so
    // now and then, or a refused identity would look like a hang.
    let waited = Instant::now();
    loop {
        match opened.recv_timeout(STILL_CONNECTING) {
            Ok(result) => {
                let _ = join.join();
                return result;
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => tracing::warn!(
                "not connected to the console at {endpoint} after {:.0} s, still trying: is it \
                 up and reachable, and (on a TLS bus) does it take this node's certificate? A \
                 refused certificate is in the console's log (\"invalid peer certificate\")",
                waited.elapsed().as_secs_f64()
            ),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                anyhow::bail!("opening the device bus panicked")
            }
        }
    }
}

/// How often a node that has not reached its console says so.
const STILL_CONNECTING: Duration = Duration::from_secs(5);

/// The bus's threads: SCHED_FIFO at `priority`, not pinned, no spin.
fn io_policy(priority: Option<u8>) -> RealtimePolicy {
    RealtimePolicy {
        fifo_priority: priority,
        cpu: CpuChoice::Any,
        spin_s: 0.0,
    }
}

fn open_here(config: &BusConfig, side: Side) -> anyhow::Result<zenoh::Session> {
    let mut c = zenoh::Config::default();
    let endpoint = serde_json::to_string(&[&config.console_endpoint])?;
    let mut settings: Vec<(&str, String)> = vec![("scouting/multicast/enabled", "false".into())];
    match side {
        Side::Console => settings.extend([
            ("mode", "\"router\"".into()),
            ("listen/endpoints", endpoint),
        ]),
        Side::Node => settings.extend([
            ("mode", "\"client\"".into()),
            ("connect/endpoints", endpoint),
            // A node started before its console, or whose console went away, keeps
            // trying, at least every second.
            ("connect/timeout_ms", "-1".into()),
            ("connect/exit_on_failure", "false".into()),
            (
                "connect/retry",
                "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2.0}".into(),
            ),
        ]),
    }
    if let Some(tls) = &config.tls {
        settings.extend(match side {
            Side::Console => tls::console_settings(tls, &config.key_prefix),
            Side::Node => tls::node_settings(tls),
        });
    }
    for (key, value) in settings {
        c.insert_json5(key, &value)
            .map_err(|e| anyhow::anyhow!("zenoh configuration {key} = {value}: {e}"))?;
    }
    zenoh::open(c)
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| {
            format!(
                "opening the device bus at {} ({})",
                config.console_endpoint,
                match side {
                    Side::Console => "listening",
                    Side::Node => "connecting",
                }
            )
        })
}

/// What the outbox publishes on top of what it is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutboxOptions {
    /// The console pings every this often, s (`None`: a node, which does not ping).
    pub ping_interval_s: Option<f64>,
    /// The outbox thread's SCHED_FIFO priority where permitted (as [`open`]'s).
    pub io_priority: Option<u8>,
}

/// SCHED_FIFO priority of the bus's threads: below the console's loop (80) and a
/// node's plant thread (70), above everything at normal scheduling.
pub const IO_PRIORITY: u8 = 60;

/// The sending end a real-time thread holds: bounded, lock-free, counted.
pub struct Outbox {
    queue: rtrb::Producer<(Topic, Body)>,
    /// The outbox thread, woken after each message.
    sender: std::thread::Thread,
    /// Messages dropped because the queue was full.
    pub dropped: Arc<AtomicU64>,
}

impl Outbox {
    /// Queues `body` on `topic` and wakes the outbox thread; never blocks (a full queue
    /// drops and counts). The wake is an atomic swap, and a futex wake only when the
    /// thread sleeps: at most one per tick, never a lock. An outbox that polled instead
    /// woke 10 000 times a second and took a tenth of a core in every process
    /// (docs/PERFORMANCE.md, "Compose").
    pub fn send(&mut self, topic: Topic, body: Body) {
        if self.queue.push((topic, body)).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        self.sender.unpark();
    }
}

/// A second way into the outbox for Zenoh's callbacks (answers to pings, a tracker
/// node's bridged laser samples); they may block briefly, the real-time threads never
/// use it.
#[derive(Clone)]
pub struct SideDoor {
    queue: Arc<std::sync::Mutex<rtrb::Producer<(Topic, Body)>>>,
    sender: std::thread::Thread,
}

impl SideDoor {
    /// Queues `body` on `topic` and wakes the outbox thread; a full queue drops it.
    pub fn send(&self, topic: Topic, body: Body) {
        let mut queue = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        let _ = queue.push((topic, body));
        drop(queue);
        self.sender.unpark();
    }
}

/// The outbox thread; stops when dropped.
pub struct OutboxThread {
    stop: Arc<AtomicBool>,
    passes: Arc<AtomicU64>,
    join: Option<std::thread::JoinHandle<()>>,
}

impl OutboxThread {
    /// How many times the thread has looked at its queues: about one a tick while
    /// messages flow, a few a second while none do.
    pub fn passes(&self) -> u64 {
        self.passes.load(Ordering::Relaxed)
    }
}

impl Drop for OutboxThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(j) = self.join.take() {
            j.thread().unpark();
            let _ = j.join();
        }
    }
}

/// The longest the outbox sleeps with nothing to send (a console wakes it sooner for
/// its pings). Senders and a stop wake it; this only bounds a wake that was missed.
const OUTBOX_IDLE: Duration = Duration::from_millis(50);

/// Starts the outbox for `topics` on `session`, sending as the process started at
/// `incarnation`. Returns the real-time end, the callbacks' end and the thread.
pub fn outbox(
    session: &zenoh::Session,
    prefix: &str,
    topics: &[Topic],
    incarnation: u64,
    options: OutboxOptions,
) -> anyhow::Result<(Outbox, SideDoor, OutboxThread)> {
    let mut publishers = Vec::with_capacity(topics.len());
    for &t in topics
        .iter()
        .chain(options.ping_interval_s.map(|_| &Topic::Ping))
    {
        let p = session
            .declare_publisher(t.key(prefix))
            .express(true)
            .priority(zenoh::qos::Priority::RealTime)
            .congestion_control(zenoh::qos::CongestionControl::Drop)
            .wait()
            .map_err(|e| anyhow::anyhow!("declaring {}: {e}", t.key(prefix)))?;
        publishers.push((t, p, 0u64));
    }
    let (tx, mut rx) = rtrb::RingBuffer::new(256);
    let (door_tx, mut door_rx) = rtrb::RingBuffer::new(64);
    let stop = Arc::new(AtomicBool::new(false));
    let dropped = Arc::new(AtomicU64::new(0));
    let stop_in = stop.clone();
    let passes = Arc::new(AtomicU64::new(0));
    let passes_in = passes.clone();
    let join = std::thread::Builder::new()
        .name("feedtrack-bus-out".into())
        .spawn(move || {
            configure_thread_named("device bus outbox thread", &io_policy(options.io_priority));
            let mut next_ping = Instant::now();
            let mut publish = |topic: Topic, body: Body| {
                if let Some((_, p, seq)) = publishers.iter_mut().find(|(t, ..)| *t == topic) {
                    let bytes = encode(&Envelope::new(incarnation, *seq, unix_ns(), body));
                    *seq += 1;
                    // A put fails only when the session is closing.
                    let _ = p.put(bytes).wait();
                }
            };
            while !stop_in.load(Ordering::Relaxed) {
                passes_in.fetch_add(1, Ordering::Relaxed);
                while let Ok((topic, body)) = rx.pop() {
                    publish(topic, body);
                }
                while let Ok((topic, body)) = door_rx.pop() {
                    publish(topic, body);
                }
                if let Some(every) = options.ping_interval_s
                    && Instant::now() >= next_ping
                {
                    publish(Topic::Ping, Body::Ping { answers: None });
                    next_ping += Duration::from_secs_f64(every);
                }
                // A message queued after the drains above makes this return at once.
                let idle = options.ping_interval_s.map_or(OUTBOX_IDLE, |_| {
                    next_ping
                        .saturating_duration_since(Instant::now())
                        .min(OUTBOX_IDLE)
                });
                std::thread::park_timeout(idle);
            }
        })?;
    let sender = join.thread().clone();
    Ok((
        Outbox {
            queue: tx,
            sender: sender.clone(),
            dropped,
        },
        SideDoor {
            queue: Arc::new(std::sync::Mutex::new(door_tx)),
            sender,
        },
        OutboxThread {
            stop,
            passes,
            join: Some(join),
        },
    ))
}

/// A subscription; undeclared when dropped.
pub type Subscription = zenoh::pubsub::Subscriber<()>;

/// Subscribes `on_message` to `topic`: every message that decodes, with the Unix time
/// it was heard, ns. Runs on Zenoh's threads. What does not decode is counted in
/// `malformed`, and the first such message of a stream is logged.
pub fn subscribe<F>(
    session: &zenoh::Session,
    prefix: &str,
    topic: Topic,
    malformed: Arc<AtomicU64>,
    on_message: F,
) -> anyhow::Result<Subscription>
where
    F: Fn(Envelope, u64) + Send + Sync + 'static,
{
    let key = topic.key(prefix);
    let name = key.clone();
    session
        .declare_subscriber(key.clone())
        .callback(move |sample: zenoh::sample::Sample| {
            let heard_ns = unix_ns();
            match super::wire::decode(&sample.payload().to_bytes()) {
                Ok(envelope) => on_message(envelope, heard_ns),
                Err(e) => {
                    if malformed.fetch_add(1, Ordering::Relaxed) == 0 {
                        tracing::warn!("device bus {name}: {e} (counted from now on)");
                    }
                }
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))
}

/// When this process started, ns: its incarnation on the wire.
pub fn incarnation() -> u64 {
    static START: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *START.get_or_init(unix_ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .expect("a free port")
    }

    /// Every message sent reaches a subscriber, and the outbox thread looks at its queue
    /// because it was woken, not on a clock: idle, it passes a few times a second. An
    /// outbox polling every 100 µs made thousands of passes in the same idle time.
    #[test]
    fn the_outbox_sends_what_it_is_given_and_sleeps_while_idle() {
        let config = BusConfig {
            key_prefix: "ft-test".into(),
            console_endpoint: format!("tcp/127.0.0.1:{}", free_port()),
            link_timeout_s: 0.05,
            ping_interval_s: 0.1,
            clock: feedtrack_profile::ClockMode::Estimate,
            startup_timeout_s: 1.0,
            compensate_leg_lag: true,
            command_playout_s: 1e-3,
            max_stream_rate_hz: 4000.0,
            tls: None,
        };
        let session = open(&config, Side::Console, None).expect("a session");
        let heard = Arc::new(AtomicU64::new(0));
        let heard_in = heard.clone();
        let _sub = subscribe(
            &session,
            &config.key_prefix,
            Topic::Legs,
            Arc::new(AtomicU64::new(0)),
            move |_, _| {
                heard_in.fetch_add(1, Ordering::Relaxed);
            },
        )
        .expect("a subscription");
        let options = OutboxOptions {
            ping_interval_s: None,
            io_priority: None,
        };
        let (mut outbox, door, thread) =
            outbox(&session, &config.key_prefix, &[Topic::Legs], 1, options).expect("an outbox");
        let legs = |step| Body::LegState {
            lengths_m: [0.6; 6],
            answers_tick: None,
            step,
        };
        const SENT: u64 = 200;
        for step in 0..SENT {
            if step % 2 == 0 {
                outbox.send(Topic::Legs, legs(step));
            } else {
                door.send(Topic::Legs, legs(step));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        for _ in 0..200 {
            if heard.load(Ordering::Relaxed) == SENT {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(heard.load(Ordering::Relaxed), SENT);
        assert_eq!(outbox.dropped.load(Ordering::Relaxed), 0);
        let before = thread.passes();
        std::thread::sleep(Duration::from_millis(500));
        let idle_passes = thread.passes() - before;
        // 500 ms at one pass per 50 ms, and a few for a slow machine.
        assert!(
            idle_passes <= 20,
            "{idle_passes} passes in 500 ms with nothing to send"
        );
    }
}
