//! The `zenoh` drivers: the three roles on device nodes across the bus (`net::bus`),
//! so the loop does not know where its devices are.
//!
//! Zenoh's threads decode what arrives and push it into one bounded lock-free queue per
//! stream; at the start of each tick ([`Links::begin_tick`]) the loop drains them
//! through a [`FreshGate`] each, keeps the newest fresh value, notes when each role was
//! last heard, and puts device clocks on its own (the node's clock minus its estimated
//! offset, minus the loop's start). A cabin sample therefore carries when it was
//! measured, and the predictor predicts over the period plus its whole age: the
//! transport delay included. Commands go out through the outbox thread.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use feedtrack_control::controller::CabinSample;
use feedtrack_control::executive::ServoGains;
use feedtrack_control::{Legs, Pose};
use hdrhistogram::Histogram;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};

use crate::bus::{self, Outbox, OutboxOptions, OutboxThread, Side, Subscription, Topic};
use crate::clock::{Exchange, OffsetEstimator};
use crate::fresh::FreshGate;
use crate::wire::{Body, Envelope, WirePose};
use feedtrack_profile::{BusConfig, ClockMode};
use feedtrack_rt::bus_report::{BusMonitor, BusReport, LatencyReport, RoleReport};
use feedtrack_rt::drivers::{
    ActuatorDriver, Drivers, LegReading, LinkLoss, Links, Role, TrackerDriver, WinchDriver,
};
use feedtrack_rt::lateness::{LatenessReader, LatenessRecorder, lateness_channel};

/// Messages a stream's queue holds: more than arrive between two ticks even after a
/// stall of the loop of tens of milliseconds.
const STREAM_CAPACITY: usize = 128;

/// What the rest of the program reads about one role's link (atomics; the loop and
/// Zenoh's threads write them).
#[derive(Debug)]
pub struct RoleStats {
    /// Messages heard.
    pub received: AtomicU64,
    /// Messages that did not decode.
    pub malformed: AtomicU64,
    /// Messages dropped because the loop's queue was full.
    pub queue_full: AtomicU64,
    /// Messages refused as stale, reordered or replayed.
    pub refused: AtomicU64,
    /// Messages of a restarted node refused during a track.
    pub restart_refused: AtomicU64,
    /// Messages refused for a sequence number too far ahead.
    pub jump_refused: AtomicU64,
    /// The newest message taken on the role's first stream: its sender's incarnation
    /// (0: none yet) and sequence number.
    pub newest: [AtomicU64; 2],
    /// Sequence numbers never seen.
    pub lost: AtomicU64,
    /// Restarts of the node taken back.
    pub restarts: AtomicU64,
    /// The node's clock minus the console's, ns, as estimated ([`i64::MIN`]: none yet).
    pub offset_ns: AtomicI64,
    /// The round trip of the exchange the estimate comes from, ns.
    pub rtt_ns: AtomicU64,
    /// Ping exchanges so far.
    pub exchanges: AtomicU64,
    /// Loop time the role was last heard, s, as `f64` bits (NaN: never).
    pub heard_s_bits: AtomicU64,
    estimator: Mutex<OffsetEstimator>,
}

impl Default for RoleStats {
    fn default() -> Self {
        RoleStats {
            received: AtomicU64::new(0),
            malformed: AtomicU64::new(0),
            queue_full: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            restart_refused: AtomicU64::new(0),
            jump_refused: AtomicU64::new(0),
            newest: Default::default(),
            lost: AtomicU64::new(0),
            restarts: AtomicU64::new(0),
            offset_ns: AtomicI64::new(i64::MIN),
            rtt_ns: AtomicU64::new(0),
            exchanges: AtomicU64::new(0),
            heard_s_bits: AtomicU64::new(f64::NAN.to_bits()),
            estimator: Mutex::new(OffsetEstimator::default()),
        }
    }
}

impl RoleStats {
    fn offset(&self) -> Option<i64> {
        let o = self.offset_ns.load(Ordering::Relaxed);
        (o != i64::MIN).then_some(o)
    }

    /// Takes an exchange with the node started at `incarnation`: a restarted node's
    /// clock may be another, so its predecessor's exchanges are forgotten.
    fn take_exchange(&self, incarnation: u64, e: Exchange) {
        let mut est = self.estimator.lock().unwrap_or_else(|p| p.into_inner());
        if est.incarnation != incarnation {
            *est = OffsetEstimator::default();
            est.incarnation = incarnation;
        }
        est.add(e);
        if let Some(best) = est.best() {
            self.rtt_ns.store(best.rtt_ns, Ordering::Relaxed);
            self.offset_ns.store(best.offset_ns, Ordering::Relaxed);
        }
        self.exchanges.store(est.count, Ordering::Relaxed);
    }
}

/// Everything measured about the bus.
pub struct BusStats {
    /// The configuration in force.
    pub config: BusConfig,
    /// Per role, in [`Role::ALL`] order.
    pub roles: [RoleStats; 3],
    /// Commands dropped because the outbox was full.
    pub outbox_dropped: Arc<AtomicU64>,
    /// Tracker sample → controller use: from when it was measured to the tick that took
    /// it, ns (the tracker's own latency, the transport and the wait for the tick).
    age_at_use: Mutex<LatenessReader>,
    /// Sent → heard for every tracker message, ns, clocks put together by the offset.
    transport: Mutex<Histogram<u64>>,
    /// Between two tracker messages heard, ns, with when the last was heard.
    gaps: Mutex<(Histogram<u64>, u64)>,
    /// Messages the access control refused, as last read ([`AclReader`]).
    acl_refused: AtomicU64,
}

impl BusStats {
    fn role(&self, role: Role) -> &RoleStats {
        &self.roles[role as usize]
    }
}

impl BusMonitor for BusStats {
    fn report(&self, now_s: f64) -> BusReport {
        let roles = Role::ALL.map(|role| {
            let s = self.role(role);
            let r = |a: &AtomicU64| a.load(Ordering::Relaxed);
            let heard = f64::from_bits(r(&s.heard_s_bits));
            RoleReport {
                role: role.name(),
                silent_ms: heard.is_finite().then(|| ((now_s - heard) * 1e3).max(0.0)),
                received: r(&s.received),
                malformed: r(&s.malformed),
                queue_full: r(&s.queue_full),
                refused: r(&s.refused),
                restart_refused: r(&s.restart_refused),
                jump_refused: r(&s.jump_refused),
                incarnation: Some(r(&s.newest[0])).filter(|&i| i != 0),
                last_seq: Some(r(&s.newest[1])).filter(|_| r(&s.newest[0]) != 0),
                lost: r(&s.lost),
                restarts: r(&s.restarts),
                clock_offset_us: s.offset().map(|o| o as f64 * 1e-3),
                rtt_us: s.offset().map(|_| r(&s.rtt_ns) as f64 * 1e-3),
                ping_exchanges: r(&s.exchanges),
            }
        });
        let age = LatencyReport::of(
            self.age_at_use
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .histogram(),
        );
        let transport = self
            .transport
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone();
        BusReport {
            endpoint: self.config.console_endpoint.clone(),
            tls: self.config.tls.is_some(),
            acl_refused: self
                .config
                .tls
                .as_ref()
                .map(|_| self.acl_refused.load(Ordering::Relaxed)),
            handshakes_failed: self
                .config
                .tls
                .as_ref()
                .map(|_| crate::tls::handshakes_failed()),
            key_prefix: self.config.key_prefix.clone(),
            clock: match self.config.clock {
                ClockMode::Estimate => "estimate",
                ClockMode::Synchronized => "synchronized",
            },
            link_timeout_ms: self.config.link_timeout_s * 1e3,
            roles: roles.to_vec(),
            outbox_dropped: self.outbox_dropped.load(Ordering::Relaxed),
            tracker_age_at_use: age,
            tracker_transport: LatencyReport::of(&transport),
            tracker_gaps: LatencyReport::of(&self.gaps.lock().unwrap_or_else(|p| p.into_inner()).0),
        }
    }
}

/// One stream into the loop.
struct Stream {
    rx: rtrb::Consumer<Envelope>,
    gate: FreshGate,
}

impl Stream {
    /// The newest fresh message of the queue; every message counts as hearing the role.
    fn drain(&mut self, now_s: f64, allow_restarts: bool, heard: &mut bool) -> Option<Envelope> {
        let mut newest = None;
        while let Ok(e) = self.rx.pop() {
            *heard = true;
            if self
                .gate
                .admit(e.incarnation, e.seq, now_s, allow_restarts)
                .is_fresh()
            {
                newest = Some(e);
            }
        }
        newest
    }
}

/// The loop's side of the bus, shared by the three drivers (on the loop's thread).
struct ConsoleBus {
    config: BusConfig,
    epoch_unix_ns: u64,
    tick: u64,
    now_s: f64,
    cabin: Stream,
    legs: Stream,
    gains: Stream,
    winches: Stream,
    heard_s: [f64; 3],
    pending_cabin: Option<CabinSample>,
    leg_reading: Option<LegReading>,
    gains_in_force: Option<[ServoGains; 6]>,
    winch_held: Option<Legs>,
    tensions: Option<Legs>,
    outbox: Outbox,
    stats: Arc<BusStats>,
    age_at_use: LatenessRecorder,
    ticks: u64,
    _subscriptions: Vec<Subscription>,
    _outbox_thread: OutboxThread,
    _acl_reader: Option<AclReader>,
    _session: zenoh::Session,
}

fn pose_of(p: &WirePose) -> Pose {
    let [w, x, y, z] = p.quaternion_wxyz;
    let [px, py, pz] = p.position_m;
    Pose::from_parts(
        Translation3::new(px, py, pz),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

/// Drive gains as they go on the wire.
pub fn gains_to_wire(g: &[ServoGains; 6]) -> [[f64; 5]; 6] {
    g.map(|s| [s.kp, s.ki, s.kd, s.kvff, s.kaff])
}

/// Drive gains from the wire.
pub fn gains_from_wire(g: &[[f64; 5]; 6]) -> [ServoGains; 6] {
    g.map(|[kp, ki, kd, kvff, kaff]| ServoGains {
        kp,
        ki,
        kd,
        kvff,
        kaff,
    })
}

impl ConsoleBus {
    /// A node's clock reading, ns, on the loop's clock, s; `None` while the node's
    /// offset is still unknown and has to be estimated.
    fn loop_time(&self, role: Role, node_ns: u64) -> Option<f64> {
        let offset = match self.config.clock {
            ClockMode::Estimate => self.stats.role(role).offset()?,
            ClockMode::Synchronized => 0,
        };
        Some((node_ns as i128 - offset as i128 - self.epoch_unix_ns as i128) as f64 * 1e-9)
    }

    fn take_in(&mut self, tick: u64, now_s: f64, allow_restarts: bool) {
        self.tick = tick;
        self.now_s = now_s;
        let mut heard = [false; 3];
        if let Some(e) = self
            .cabin
            .drain(now_s, allow_restarts, &mut heard[Role::Tracker as usize])
            && let Body::CabinPose { measured_ns, pose } = e.body
            // A sample whose time is not yet known on the loop's clock is not used.
            && let Some(t_s) = self.loop_time(Role::Tracker, measured_ns)
        {
            self.pending_cabin = Some(CabinSample {
                t_s,
                pose: pose_of(&pose),
            });
        }
        if let Some(e) =
            self.legs
                .drain(now_s, allow_restarts, &mut heard[Role::Actuators as usize])
            && let Body::LegState {
                lengths_m,
                answers_tick,
                step,
            } = e.body
        {
            self.leg_reading = Some(LegReading {
                t_s: self
                    .loop_time(Role::Actuators, e.sent_ns)
                    .unwrap_or(f64::NAN),
                lengths_m: Legs::from(lengths_m),
                answers_tick: answers_tick.filter(|_| self.config.compensate_leg_lag),
                step: Some(step),
            });
        }
        if let Some(e) =
            self.gains
                .drain(now_s, allow_restarts, &mut heard[Role::Actuators as usize])
            && let Body::ServoGains(g) = e.body
        {
            self.gains_in_force = Some(gains_from_wire(&g));
        }
        if let Some(e) =
            self.winches
                .drain(now_s, allow_restarts, &mut heard[Role::Winches as usize])
            && let Body::WinchState { held_m, tensions_n } = e.body
        {
            self.winch_held = Some(Legs::from(held_m));
            self.tensions = tensions_n.map(Legs::from);
        }
        for role in Role::ALL {
            if heard[role as usize] {
                self.heard_s[role as usize] = now_s;
                self.stats
                    .role(role)
                    .heard_s_bits
                    .store(now_s.to_bits(), Ordering::Relaxed);
            }
        }
        // The gates' counters, now and then (a handful of relaxed stores).
        self.ticks += 1;
        if self.ticks.is_multiple_of(100) {
            self.publish_counters();
        }
    }

    fn publish_counters(&mut self) {
        let tracker = [self.cabin.gate];
        let actuators = [self.legs.gate, self.gains.gate];
        let winches = [self.winches.gate];
        let gates: [(Role, &[FreshGate]); 3] = [
            (Role::Tracker, &tracker),
            (Role::Actuators, &actuators),
            (Role::Winches, &winches),
        ];
        for (role, gs) in gates {
            let s = self.stats.role(role);
            let sum = |f: fn(&FreshGate) -> u64| gs.iter().map(f).sum::<u64>();
            s.refused.store(sum(|g| g.refused), Ordering::Relaxed);
            s.restart_refused
                .store(sum(|g| g.restart_refused), Ordering::Relaxed);
            s.jump_refused
                .store(sum(|g| g.jump_refused), Ordering::Relaxed);
            if let Some((incarnation, seq)) = gs[0].newest() {
                s.newest[1].store(seq, Ordering::Relaxed);
                s.newest[0].store(incarnation, Ordering::Relaxed);
            }
            s.lost.store(sum(|g| g.lost), Ordering::Relaxed);
            s.restarts.store(sum(|g| g.restarts), Ordering::Relaxed);
        }
        self.age_at_use.publish();
    }
}

struct Shared(Rc<RefCell<ConsoleBus>>);

impl Links for Shared {
    fn start_clock(&mut self, epoch_unix_ns: u64) {
        self.0.borrow_mut().epoch_unix_ns = epoch_unix_ns;
    }
    fn begin_tick(&mut self, tick: u64, now_s: f64, allow_restarts: bool) {
        self.0.borrow_mut().take_in(tick, now_s, allow_restarts);
    }
    fn lost(&self) -> Option<LinkLoss> {
        let bus = self.0.borrow();
        Role::ALL
            .into_iter()
            .map(|role| LinkLoss {
                role,
                silent_s: bus.now_s - bus.heard_s[role as usize],
            })
            .filter(|l| l.silent_s.is_nan() || l.silent_s > bus.config.link_timeout_s)
            .max_by(|a, b| a.silent_s.total_cmp(&b.silent_s))
    }
}

impl TrackerDriver for Shared {
    fn newest(&mut self) -> Option<CabinSample> {
        let mut bus = self.0.borrow_mut();
        let sample = bus.pending_cabin.take()?;
        let age_ns = (bus.now_s - sample.t_s) * 1e9;
        bus.age_at_use.record(age_ns as i64);
        Some(sample)
    }
}

impl ActuatorDriver for Shared {
    fn read(&mut self) -> LegReading {
        let bus = self.0.borrow();
        // Never `None` once built: the factory waits for the first reading.
        bus.leg_reading.unwrap_or(LegReading {
            t_s: f64::NAN,
            lengths_m: Legs::repeat(f64::NAN),
            answers_tick: None,
            step: None,
        })
    }
    fn command(&mut self, lengths_m: &Legs) {
        let mut bus = self.0.borrow_mut();
        let body = Body::LegCommands {
            tick: bus.tick,
            lengths_m: (*lengths_m).into(),
        };
        bus.outbox.send(Topic::LegCommands, body);
    }
    fn servo_gains(&mut self) -> [ServoGains; 6] {
        let bus = self.0.borrow();
        bus.gains_in_force
            .expect("the factory waits for the drives' gains")
    }
    fn set_servo_gains(&mut self, gains: &[ServoGains; 6]) {
        let mut bus = self.0.borrow_mut();
        bus.gains_in_force = Some(*gains);
        bus.outbox
            .send(Topic::SetGains, Body::ServoGains(gains_to_wire(gains)));
    }
}

impl WinchDriver for Shared {
    fn command(&mut self, unstretched_m: &Legs) {
        let l: [f64; 6] = (*unstretched_m).into();
        self.0
            .borrow_mut()
            .outbox
            .send(Topic::CableCommands, Body::CableCommands(l));
    }
    fn read_back(&mut self) -> Option<Legs> {
        self.0.borrow().winch_held
    }
    fn tensions_n(&mut self) -> Option<Legs> {
        self.0.borrow().tensions
    }
}

/// Reads the access control's refusals from the console's Zenoh statistics once a
/// second, on a thread of its own (a query of the admin space; never on the loop).
struct AclReader {
    stop: Arc<AtomicBool>,
    join: Option<std::thread::JoinHandle<()>>,
}

impl AclReader {
    const EVERY: Duration = Duration::from_secs(1);

    fn start(session: zenoh::Session, stats: Arc<BusStats>) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let stop_in = stop.clone();
        let join = std::thread::Builder::new()
            .name("feedtrack-bus-acl".into())
            .spawn(move || {
                while !stop_in.load(Ordering::Relaxed) {
                    if let Some(n) = crate::tls::refused_by_access_control(&session) {
                        stats.acl_refused.fetch_max(n, Ordering::Relaxed);
                    }
                    std::thread::park_timeout(Self::EVERY);
                }
            })?;
        Ok(AclReader {
            stop,
            join: Some(join),
        })
    }
}

impl Drop for AclReader {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(join) = self.join.take() {
            join.thread().unpark();
            let _ = join.join();
        }
    }
}

/// The console's end of the bus, opened off the loop's thread (so Zenoh's threads and
/// the outbox's are not born real-time and pinned beside the loop); [`Self::into_drivers`]
/// finishes on the loop's thread.
pub struct ZenohSetup {
    bus: ConsoleBus,
    /// What the API shows of the bus.
    pub stats: Arc<BusStats>,
}

impl ZenohSetup {
    /// Opens the console's end of the bus (listening on the endpoint), subscribes and
    /// starts the outbox.
    pub fn open(config: &BusConfig) -> anyhow::Result<Self> {
        // The loop runs at SCHED_FIFO where permitted, and so does its bus.
        let session = bus::open(config, Side::Console, Some(bus::IO_PRIORITY))?;
        let (age_at_use, age_reader) = lateness_channel();
        let stats = Arc::new(BusStats {
            config: config.clone(),
            roles: Default::default(),
            outbox_dropped: Arc::new(AtomicU64::new(0)),
            age_at_use: Mutex::new(age_reader),
            transport: Mutex::new(feedtrack_rt::lateness::new_histogram()),
            gaps: Mutex::new((feedtrack_rt::lateness::new_histogram(), 0)),
            acl_refused: AtomicU64::new(0),
        });
        let acl_reader = match config.tls {
            Some(_) => Some(AclReader::start(session.clone(), stats.clone())?),
            None => None,
        };
        let prefix = config.key_prefix.clone();
        let (outbox, _door, outbox_thread) = bus::outbox(
            &session,
            &prefix,
            &[Topic::LegCommands, Topic::SetGains, Topic::CableCommands],
            bus::incarnation(),
            OutboxOptions {
                ping_interval_s: Some(config.ping_interval_s),
                io_priority: Some(bus::IO_PRIORITY),
            },
        )?;
        let mut subscriptions = Vec::new();
        let mut stream = |topic: Topic, role: Role| -> anyhow::Result<Stream> {
            let (tx, rx) = rtrb::RingBuffer::new(STREAM_CAPACITY);
            let tx = Mutex::new(tx);
            let st = stats.clone();
            let malformed = Arc::new(AtomicU64::new(0));
            let track_transport = topic == Topic::Cabin;
            let m2 = malformed.clone();
            subscriptions.push(bus::subscribe(
                &session,
                &prefix,
                topic,
                malformed,
                move |e, heard_ns| {
                    let s = st.role(role);
                    s.received.fetch_add(1, Ordering::Relaxed);
                    s.malformed
                        .store(m2.load(Ordering::Relaxed), Ordering::Relaxed);
                    if track_transport {
                        let mut gaps = st.gaps.lock().unwrap_or_else(|p| p.into_inner());
                        if gaps.1 != 0 {
                            let gap = heard_ns.saturating_sub(gaps.1);
                            gaps.0.saturating_record(gap);
                        }
                        gaps.1 = heard_ns;
                        drop(gaps);
                        let offset = s.offset().unwrap_or(0) as i128;
                        let ns = heard_ns as i128 - e.sent_ns as i128 + offset;
                        st.transport
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .saturating_record(ns.max(0) as u64);
                    }
                    let mut q = tx.lock().unwrap_or_else(|p| p.into_inner());
                    if q.push(e).is_err() {
                        s.queue_full.fetch_add(1, Ordering::Relaxed);
                    }
                },
            )?);
            Ok(Stream {
                rx,
                gate: FreshGate::new(config.max_stream_rate_hz),
            })
        };
        let cabin = stream(Topic::Cabin, Role::Tracker)?;
        let legs = stream(Topic::Legs, Role::Actuators)?;
        let gains = stream(Topic::GainsInForce, Role::Actuators)?;
        let winches = stream(Topic::Winches, Role::Winches)?;
        for role in Role::ALL {
            let st = stats.clone();
            subscriptions.push(bus::subscribe(
                &session,
                &prefix,
                Topic::Pong(role),
                Arc::new(AtomicU64::new(0)),
                move |e, heard_ns| {
                    if let Body::Ping { answers: Some(a) } = e.body
                        && let Some(x) =
                            Exchange::of(a.ping_sent_ns, a.received_ns, e.sent_ns, heard_ns)
                    {
                        st.role(role).take_exchange(e.incarnation, x);
                    }
                },
            )?);
        }
        let bus = ConsoleBus {
            config: config.clone(),
            epoch_unix_ns: feedtrack_rt::wall_clock::unix_ns(),
            tick: 0,
            now_s: 0.0,
            cabin,
            legs,
            gains,
            winches,
            heard_s: [f64::NAN; 3],
            pending_cabin: None,
            leg_reading: None,
            gains_in_force: None,
            winch_held: None,
            tensions: None,
            outbox,
            stats: stats.clone(),
            age_at_use,
            ticks: 0,
            _subscriptions: subscriptions,
            _outbox_thread: outbox_thread,
            _acl_reader: acl_reader,
            _session: session,
        };
        Ok(ZenohSetup { bus, stats })
    }

    /// Waits up to the start-up timeout for the actuators' legs and gains and the
    /// winches' lengths, which the loop starts from, and hands out the drivers.
    pub fn into_drivers(self) -> anyhow::Result<Drivers> {
        let mut console = self.bus;
        let config = console.config.clone();
        let deadline = Instant::now() + Duration::from_secs_f64(config.startup_timeout_s);
        loop {
            console.take_in(0, 0.0, true);
            let missing: Vec<&str> = [
                (
                    console.leg_reading.is_none(),
                    "leg lengths from the actuators",
                ),
                (
                    console.gains_in_force.is_none(),
                    "drive gains from the actuators",
                ),
                (
                    console.winch_held.is_none(),
                    "cable lengths from the winches",
                ),
            ]
            .into_iter()
            .filter_map(|(m, what)| m.then_some(what))
            .collect();
            if missing.is_empty() {
                break;
            }
            if Instant::now() >= deadline {
                anyhow::bail!(
                    "no {} within {:.1} s on the device bus {} (prefix {:?}): are the device \
                     nodes (`feedtrack node ...`) running and connected to it?",
                    missing.join(", no "),
                    config.startup_timeout_s,
                    config.console_endpoint,
                    config.key_prefix
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let shared = Rc::new(RefCell::new(console));
        Ok(Drivers {
            tracker: Box::new(Shared(shared.clone())),
            actuators: Box::new(Shared(shared.clone())),
            winches: Box::new(Shared(shared.clone())),
            simulation: None,
            links: Some(Box::new(Shared(shared))),
        })
    }
}
