//! `feedtrack node`: one device computer on the bus. It bridges a device to the bus;
//! the devices here are simulated, so a node runs the simulated plant in real time on a
//! thread of its own, as the console's `sim` drivers would, and serves one role of it
//! (`tracker`, `actuators`, `winches`) or all three (`plant`).
//!
//! Every node hears every command stream, so the plant of a single-role node moves as
//! the console commands it: three single-role nodes started together with one seed are
//! three copies of one machine, each reporting its own device.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use feedtrack_control::Legs;

use super::bus::{self, OutboxOptions, Side, Topic};
use super::fresh::{Admission, FreshGate};
use super::playout::{Command, PENDING, Played, Playout, PlayoutConfig};
use super::wire::{Body, Envelope, PingAnswer, WirePose};
use crate::zenoh_drivers::{gains_from_wire, gains_to_wire};
use feedtrack_profile::Profile;
use feedtrack_rt::drivers::Role;
use feedtrack_rt::realtime_thread::{RealtimePolicy, configure_thread_named};
use feedtrack_rt::sim_drivers::{SimMachine, SimOptions};
use feedtrack_rt::ticker::{Tick, Ticker};

/// A late leg command is extrapolated for at most this long, s; then the drives hold.
const EXTRAPOLATE_S: f64 = 0.02;

/// How often a node logs its counters.
const REPORT_EVERY: Duration = Duration::from_secs(10);

/// A step this late is told at once (s): a third of the shipped profile's tracker
/// timeout (100 ms), which a stalled node would exhaust.
const STALL_S: f64 = 0.03;

/// What a node serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum NodeKind {
    /// The laser tracker.
    Tracker,
    /// The Stewart platform's actuators.
    Actuators,
    /// The winches.
    Winches,
    /// All three from one simulated plant.
    Plant,
}

impl NodeKind {
    /// The roles it serves.
    pub fn roles(self) -> &'static [Role] {
        match self {
            NodeKind::Tracker => &[Role::Tracker],
            NodeKind::Actuators => &[Role::Actuators],
            NodeKind::Winches => &[Role::Winches],
            NodeKind::Plant => &Role::ALL,
        }
    }
}

/// Where a tracker node's cabin samples come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Laser {
    /// The node's own copy of the simulated plant.
    Plant,
    /// The laser head of a plant node on the bus that does not serve the tracker
    /// (`Topic::Laser`): the node only bridges it, as a tracker computer bridges its
    /// laser, so it can stop and come back while the plant goes on.
    Bus,
}

/// The roles `kinds` serve together, each once, in [`Role::ALL`] order.
pub fn roles_of(kinds: &[NodeKind]) -> Vec<Role> {
    Role::ALL
        .into_iter()
        .filter(|r| kinds.iter().any(|k| k.roles().contains(r)))
        .collect()
}

/// How a node runs.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    /// What it serves.
    pub roles: Vec<Role>,
    /// Where the tracker's samples come from.
    pub laser: Laser,
    /// Replaces the profile's `[network] console_endpoint`.
    pub bus_endpoint: Option<String>,
    /// The simulated plant.
    pub sim: SimOptions,
    /// The plant thread's scheduling.
    pub policy: RealtimePolicy,
    /// Drive gains in force are reported every this many ticks (and after a change).
    pub gains_report_ticks: u64,
}

/// A node's counters.
#[derive(Debug, Default)]
pub struct NodeCounters {
    /// Plant steps.
    pub ticks: AtomicU64,
    /// Commands taken.
    pub commands: AtomicU64,
    /// Commands refused as stale or reordered.
    pub refused: AtomicU64,
    /// Steps that began more than a period late.
    pub missed_deadlines: AtomicU64,
    /// Largest lateness of a step, ns.
    pub max_late_ns: AtomicU64,
    /// Steps whose leg command was late and extrapolated.
    pub extrapolated: AtomicU64,
    /// Leg commands superseded by a newer one due at the same step.
    pub skipped: AtomicU64,
}

/// One command stream into the plant thread, each message with when it was heard.
struct Commands {
    rx: rtrb::Consumer<(Envelope, u64)>,
    gate: FreshGate,
}

impl Commands {
    /// Every message that arrived, in order: the fresh ones to `take` with when they
    /// were heard and how the gate took them, the others counted.
    fn drain(&mut self, counters: &NodeCounters, mut take: impl FnMut(Envelope, u64, Admission)) {
        while let Ok((e, heard_ns)) = self.rx.pop() {
            // A restarted console is always taken: the node has no run to protect.
            let admission = self
                .gate
                .admit(e.incarnation, e.seq, heard_ns as f64 * 1e-9, true);
            if admission.is_fresh() {
                counters.commands.fetch_add(1, Ordering::Relaxed);
                take(e, heard_ns, admission);
            } else {
                counters.refused.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// The newest fresh message's body.
    fn newest(&mut self, counters: &NodeCounters) -> Option<Body> {
        let mut newest = None;
        self.drain(counters, |e, _, _| newest = Some(e.body));
        newest
    }
}

/// The leg commands into the plant thread, played at their ticks.
struct LegCommands {
    stream: Commands,
    playout: Playout,
}

impl LegCommands {
    /// Takes what arrived, then what the drives get at `step`.
    fn step(&mut self, step: u64, epoch_ns: u64, counters: &NodeCounters) -> Option<Played> {
        let playout = &mut self.playout;
        self.stream.drain(counters, |e, heard_ns, admission| {
            if admission == Admission::Restarted {
                playout.restart();
            }
            if let Body::LegCommands { tick, lengths_m } = e.body {
                playout.heard(Command { tick, lengths_m }, heard_ns, epoch_ns);
            }
        });
        let played = self.playout.step(step);
        let s = self.playout.stats;
        counters
            .extrapolated
            .store(s.extrapolated, Ordering::Relaxed);
        counters.skipped.store(s.skipped, Ordering::Relaxed);
        played
    }
}

/// How long a starting node listens for the console's cable commands before it takes
/// its plant to be the first copy of the machine, s.
const JOIN_LISTEN_S: f64 = 0.3;

/// Where the plant copy of a node starts. A node that joins a machine already under
/// command (restarted while the console holds the cabin) hears the winches' lengths
/// within a tick or two: its copy then starts at rest where those cables hold the cabin,
/// as the one real machine is, not at a park pose the cables would swing it away from
/// (by metres, from the zenith). A node that hears nothing starts at `sim`'s park pose.
fn join_the_machine(
    mut sim: SimOptions,
    cable_commands: &mut Commands,
    counters: &NodeCounters,
    controller: &feedtrack_control::controller::ControllerConfig,
    site: feedtrack_control::frames::Site,
) -> anyhow::Result<SimOptions> {
    let until = Instant::now() + Duration::from_secs_f64(JOIN_LISTEN_S);
    let heard = loop {
        if let Some(Body::CableCommands(l)) = cable_commands.newest(counters) {
            break Some(Legs::from(l));
        }
        if Instant::now() >= until {
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    if let Some(cables) = heard {
        let guess = match sim.park_cabin {
            Some(p) => p,
            None => feedtrack_rt::sim_drivers::zenith_park_pose(site, controller)?,
        };
        let held = controller
            .cables
            .pose_held_by(&cables, &guess)
            .map_err(|e| anyhow::anyhow!("the pose the console's cables hold: {e}"))?;
        let t = held.translation.vector;
        tracing::info!(
            "node: joins a machine under command; its plant starts at rest where the cables hold the cabin, ({:.3}, {:.3}, {:.3}) m",
            t.x,
            t.y,
            t.z
        );
        sim.park_cabin = Some(held);
    }
    Ok(sim)
}

/// Runs a node until `stop` is set: opens the bus, subscribes, and steps the plant in
/// real time. Returns once the plant thread has ended.
pub fn run(
    profile: &Profile,
    options: NodeOptions,
    stop: Arc<AtomicBool>,
    counters: Arc<NodeCounters>,
) -> anyhow::Result<()> {
    if let Some(p) = profile.problems().first() {
        anyhow::bail!("profile: {p}");
    }
    let plant_config = profile
        .plant_config()
        .map_err(|e| anyhow::anyhow!("a node simulates its devices from [sim]: {e:#}"))?;
    let controller = profile.controller_config()?;
    let site = profile.site();
    let config = profile.bus_config(options.bus_endpoint.as_deref())?;
    if let Some(tls) = &config.tls {
        super::tls::check_node_identity(tls, &options.roles)?;
    }
    // A node's bus runs at real-time priority when its plant thread does.
    let io_priority = options.policy.fifo_priority.map(|_| bus::IO_PRIORITY);
    let session = bus::open(&config, Side::Node, io_priority)?;
    let prefix = config.key_prefix.clone();
    let roles = options.roles.as_slice();
    let serves = |r: Role| roles.contains(&r);
    if options.laser == Laser::Bus {
        if roles != [Role::Tracker] {
            anyhow::bail!("--laser bus is for a node that serves the tracker alone");
        }
        return bridge_laser(&session, &prefix, io_priority, stop);
    }

    let mut topics = Vec::new();
    if serves(Role::Tracker) {
        topics.push(Topic::Cabin);
    }
    if serves(Role::Actuators) {
        topics.extend([Topic::Legs, Topic::GainsInForce]);
    }
    if serves(Role::Winches) {
        topics.push(Topic::Winches);
    }
    let laser_out = !serves(Role::Tracker);
    if laser_out {
        topics.push(Topic::Laser);
    }
    topics.extend(roles.iter().map(|&r| Topic::Pong(r)));
    let (mut outbox, door, _outbox_thread) = bus::outbox(
        &session,
        &prefix,
        &topics,
        bus::incarnation(),
        OutboxOptions {
            ping_interval_s: None,
            io_priority,
        },
    )?;

    let mut subscriptions = Vec::new();
    let mut commands = |topic: Topic, capacity: usize| -> anyhow::Result<Commands> {
        let (tx, rx) = rtrb::RingBuffer::new(capacity);
        let tx = Mutex::new(tx);
        subscriptions.push(bus::subscribe(
            &session,
            &prefix,
            topic,
            Arc::new(AtomicU64::new(0)),
            move |e, heard_ns| {
                let _ = tx
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push((e, heard_ns));
            },
        )?);
        Ok(Commands {
            rx,
            gate: FreshGate::new(config.max_stream_rate_hz),
        })
    };
    let mut leg_commands = LegCommands {
        stream: commands(Topic::LegCommands, PENDING)?,
        playout: Playout::new(PlayoutConfig {
            period_s: controller.period_s,
            margin_s: config.command_playout_s,
            max_extrapolate_ticks: (EXTRAPOLATE_S / controller.period_s).round() as u64,
            min_length_m: controller.limits.min_length(),
            max_length_m: controller.limits.max_length(),
        }),
    };
    let mut set_gains = commands(Topic::SetGains, 128)?;
    let mut cable_commands = commands(Topic::CableCommands, 128)?;
    subscriptions.push(answer_pings(&session, &prefix, roles.to_vec(), door)?);

    let period_s = controller.period_s;
    let policy = options.policy;
    let report_counters = counters.clone();
    let outbox_dropped = outbox.dropped.clone();
    let gains_every = options.gains_report_ticks.max(1);
    let sim = options.sim.clone();
    let served: Vec<Role> = roles.to_vec();
    let plant_thread = std::thread::Builder::new()
        .name("feedtrack-node-plant".into())
        .spawn(move || -> anyhow::Result<()> {
            configure_thread_named("node plant thread", &policy);
            let sim = join_the_machine(sim, &mut cable_commands, &counters, &controller, site)?;
            let mut d = SimMachine::new(&plant_config, &controller, site, sim)?.into_drivers();
            let serves = |r: Role| served.contains(&r);
            let period_ns = (period_s * 1e9).round() as u64;
            let mut ticker =
                Ticker::new(period_ns, Duration::from_secs_f64(policy.spin_s.max(0.0)));
            let epoch_ns = feedtrack_rt::wall_clock::unix_ns() + period_ns;
            let mut gains_changed = true;
            let mut answers_tick = None;
            while !stop.load(Ordering::Relaxed) {
                let worst_before = ticker.max_late_ns();
                let Tick {
                    index: k,
                    late_ns,
                    missed,
                    ..
                } = ticker.wait();
                if missed {
                    counters
                        .missed_deadlines
                        .store(ticker.missed_deadlines(), Ordering::Relaxed);
                }
                if late_ns > worst_before {
                    counters.max_late_ns.store(late_ns, Ordering::Relaxed);
                }
                if let Some(p) = leg_commands.step(k, epoch_ns, &counters) {
                    d.actuators.command(&Legs::from(p.command.lengths_m));
                    answers_tick = Some(p.command.tick);
                }
                if let Some(Body::ServoGains(g)) = set_gains.newest(&counters) {
                    d.actuators.set_servo_gains(&gains_from_wire(&g));
                    gains_changed = true;
                }
                if let Some(Body::CableCommands(l)) = cable_commands.newest(&counters) {
                    d.winches.command(&Legs::from(l));
                }
                // The step answers the commands just taken; what is read after it is
                // what they did.
                if let Some(s) = d.simulation.as_mut() {
                    s.advance(period_s);
                }
                // The tracker's sample is taken every step, so none arrives late.
                let cabin = d.tracker.newest();
                if let Some(s) = cabin {
                    let q = s.pose.rotation.into_inner();
                    let t = s.pose.translation.vector;
                    outbox.send(
                        if laser_out {
                            Topic::Laser
                        } else {
                            Topic::Cabin
                        },
                        Body::CabinPose {
                            measured_ns: epoch_ns + (s.t_s.max(0.0) * 1e9).round() as u64,
                            pose: WirePose {
                                position_m: [t.x, t.y, t.z],
                                quaternion_wxyz: [q.w, q.i, q.j, q.k],
                            },
                        },
                    );
                }
                if serves(Role::Actuators) {
                    let legs: [f64; 6] = d.actuators.read().lengths_m.into();
                    outbox.send(
                        Topic::Legs,
                        Body::LegState {
                            lengths_m: legs,
                            answers_tick,
                            step: k,
                        },
                    );
                    if gains_changed || k.is_multiple_of(gains_every) {
                        let g = d.actuators.servo_gains();
                        outbox.send(Topic::GainsInForce, Body::ServoGains(gains_to_wire(&g)));
                        gains_changed = false;
                    }
                }
                if serves(Role::Winches)
                    && let Some(held) = d.winches.read_back()
                {
                    let tensions_n = d.winches.tensions_n().map(Into::into);
                    outbox.send(
                        Topic::Winches,
                        Body::WinchState {
                            held_m: held.into(),
                            tensions_n,
                        },
                    );
                }
                counters.ticks.store(ticker.ticks(), Ordering::Relaxed);
            }
            Ok(())
        })?;
    // A line now and then, for whoever watches the node's computer, and one at once
    // when a step comes later than ever and by more than a console would wait for a
    // sample: which thread stalled is then in the node's log before the console faults.
    let mut next_report = Instant::now() + REPORT_EVERY;
    let mut worst_told_ns = (STALL_S * 1e9) as u64;
    while !plant_thread.is_finished() {
        std::thread::sleep(Duration::from_millis(100));
        let worst_ns = report_counters.max_late_ns.load(Ordering::Relaxed);
        if worst_ns > worst_told_ns {
            worst_told_ns = worst_ns;
            tracing::warn!(
                "node: a step came {:.1} ms late, the latest yet (by step {})",
                worst_ns as f64 * 1e-6,
                report_counters.ticks.load(Ordering::Relaxed)
            );
        }
        if Instant::now() >= next_report {
            next_report += REPORT_EVERY;
            let r = |a: &AtomicU64| a.load(Ordering::Relaxed);
            tracing::info!(
                "node: {} steps, {} late by more than a period (worst {:.1} ms), {} commands \
                 taken, {} refused as stale, leg commands late and extrapolated {}, \
                 superseded {}, outbox dropped {}",
                r(&report_counters.ticks),
                r(&report_counters.missed_deadlines),
                r(&report_counters.max_late_ns) as f64 * 1e-6,
                r(&report_counters.commands),
                r(&report_counters.refused),
                r(&report_counters.extrapolated),
                r(&report_counters.skipped),
                r(&outbox_dropped),
            );
        }
    }
    let result = plant_thread
        .join()
        .map_err(|_| anyhow::anyhow!("the node's plant thread panicked"))?;
    drop(subscriptions);
    result
}

/// A tracker node whose laser is a plant node's: every head sample goes on as this
/// node's own, with its own incarnation and sequence (the measurement time is kept).
fn bridge_laser(
    session: &zenoh::Session,
    prefix: &str,
    io_priority: Option<u8>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<()> {
    let (_outbox, door, _outbox_thread) = bus::outbox(
        session,
        prefix,
        &[Topic::Cabin, Topic::Pong(Role::Tracker)],
        bus::incarnation(),
        OutboxOptions {
            ping_interval_s: None,
            io_priority,
        },
    )?;
    let laser_door = door.clone();
    let _laser = bus::subscribe(
        session,
        prefix,
        Topic::Laser,
        Arc::new(AtomicU64::new(0)),
        move |e, _| {
            if let Body::CabinPose { .. } = e.body {
                laser_door.send(Topic::Cabin, e.body);
            }
        },
    )?;
    let _pings = answer_pings(session, prefix, vec![Role::Tracker], door)?;
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// Answers every ping of the console once for each of `roles`, through the outbox's
/// side door (the answer's own `sent_ns` is stamped when it leaves).
fn answer_pings(
    session: &zenoh::Session,
    prefix: &str,
    roles: Vec<Role>,
    door: bus::SideDoor,
) -> anyhow::Result<bus::Subscription> {
    bus::subscribe(
        session,
        prefix,
        Topic::Ping,
        Arc::new(AtomicU64::new(0)),
        move |e, heard_ns| {
            if let Body::Ping { answers: None } = e.body {
                let answer = Body::Ping {
                    answers: Some(PingAnswer {
                        ping_sent_ns: e.sent_ns,
                        received_ns: heard_ns,
                    }),
                };
                for &role in &roles {
                    door.send(Topic::Pong(role), answer);
                }
            }
        },
    )
}
