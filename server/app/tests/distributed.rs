//! The console and its devices as separate processes on loopback, over Zenoh with
//! multicast scouting off and one explicit endpoint (`sim-50m-zenoh.toml`): an
//! observation runs and is recorded as with the built-in simulator; a killed tracker
//! node faults the run within the watchdog time, and once restarted is taken back by a
//! fault reset; on a TLS bus, forged, jumped and foreign messages are refused, counted,
//! and change nothing.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::nodes::{Node, TEST_WATCHDOG_MS, free_port, test_profile};
use common::{Server, get_value, post_json, wait_for_mode, wait_for_run_end};
use serde_json::{Value, json};

/// The paper's track from its start for half a degree of hour angle at 5 mm/s: about
/// 28 s of tracking after the 5 s settle.
fn short_observation() -> Value {
    json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0,
        "hour_angle_end_deg": -7.5, "feed_speed_mm_s": 5.0})
}

/// One test at a time: each runs a console and its nodes in real time on a small
/// machine.
static SERIAL: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// The console on the bus at `endpoint`.
fn console(endpoint: &str) -> Server {
    let profile = test_profile();
    Server::start(&[
        "--profile",
        profile.to_str().unwrap(),
        "--bus",
        endpoint,
        "--sim-park",
        "paper-start",
    ])
}

/// Waits until the console hears every device and knows its clock offset.
async fn wait_for_devices(c: &reqwest::Client, s: &Server) {
    let t0 = Instant::now();
    loop {
        let bus = get_value(c, s, "bus").await;
        let ready = ["tracker", "actuators", "winches"].iter().all(|name| {
            let r = role(&bus, name);
            r["silent_ms"].as_f64().is_some_and(|ms| ms < 100.0) && !r["clock_offset_us"].is_null()
        });
        if ready {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "devices not all heard: {bus}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Runs `observation` to its end; the run as `GET /runs/{id}` gives it.
async fn run_to_end(c: &reqwest::Client, s: &Server, observation: &Value) -> Value {
    let (code, body) = post_json(c, s, "observations", Some(observation)).await;
    assert_eq!(code, 201, "{body}");
    wait_for_run_end(
        c,
        s,
        body["run_id"].as_u64().unwrap(),
        Duration::from_secs(120),
    )
    .await
}

fn metric(run: &Value, name: &str, stat: &str) -> f64 {
    run["metrics"][name][stat]
        .as_f64()
        .unwrap_or_else(|| panic!("no {name}.{stat} in {run}"))
}

/// Polls `GET /health` every 50 ms until `done` holds for its status and body, at most
/// `polls` times; the last answer.
async fn health_until(
    c: &reqwest::Client,
    s: &Server,
    polls: u32,
    done: impl Fn(u16, &Value) -> bool,
) -> (u16, Value) {
    let mut last = (0, Value::Null);
    let t0 = Instant::now();
    for n in 1..=polls {
        let r = c.get(s.url("health")).send().await.unwrap();
        let code = r.status().as_u16();
        last = (code, r.json().await.unwrap());
        if done(last.0, &last.1) {
            // Measured, not asserted.
            eprintln!("/health {code} after {n} polls, {:?}", t0.elapsed());
            return last;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!(
        "/health never as wanted in {polls} polls: {} {}",
        last.0, last.1
    );
}

fn link<'a>(health: &'a Value, name: &str) -> &'a Value {
    health["bus"]["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["role"] == name)
        .unwrap_or_else(|| panic!("no {name} link in {health}"))
}

fn role<'a>(bus: &'a Value, name: &str) -> &'a Value {
    bus["roles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["role"] == name)
        .unwrap()
}

#[tokio::test]
async fn an_observation_over_the_bus_is_recorded_as_with_the_built_in_simulator() {
    let _one = SERIAL.lock().await;
    let builtin = Server::start(&["--sim-park", "paper-start"]);
    let c = builtin.client();
    let reference = run_to_end(&c, &builtin, &short_observation()).await;
    drop(builtin);
    assert_eq!(reference["outcome"], "completed", "{reference}");

    // The plant node's clock runs 250 ms ahead: the console must find that out.
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let node = Node::start("plant", &endpoint, &["--clock-skew-ms", "250"]);
    let server = console(&endpoint);
    let c = server.client();
    wait_for_devices(&c, &server).await;
    let run = run_to_end(&c, &server, &short_observation()).await;
    let bus = get_value(&c, &server, "bus").await;
    assert_eq!(
        run["outcome"],
        "completed",
        "{run}\n{bus}\n{}",
        node.log_text()
    );

    // The same track stored tick for tick, with the same accuracy: on the crossed legs,
    // over seven runs here, the bus's RMS was 0 to 6 % above the built-in one in
    // position and 0 to 11 % in pointing (the bus's timing jitter), both ten times
    // inside the specification. On the V legs and the two cable rings one run of five
    // on a clean clone was 28 % above in pointing (0.0069° against 0.0054°, still ten
    // times inside the specification), the others within 25 %: the buildable machine
    // is less damped (docs/CONTROL.md), so the bus's jitter costs it more pointing; the
    // pointing tolerance is 40 % until that spread is measured again. The measured feed
    // (leg feedback composed with the tracker's cabin) is what both can report; only
    // the built-in simulator knows the true feed.
    let ticks = |r: &Value| r["ticks"].as_i64().unwrap();
    assert!(
        (ticks(&run) - ticks(&reference)).abs() <= 2,
        "{} ticks on the bus, {} built in",
        ticks(&run),
        ticks(&reference)
    );
    for (name, tolerance) in [
        ("feed_meas_pos_err_mm", 0.25),
        ("feed_meas_point_err_deg", 0.40),
    ] {
        let (bus, local) = (metric(&run, name, "rms"), metric(&reference, name, "rms"));
        assert!(
            (bus - local).abs() <= tolerance * local,
            "{name}: RMS {bus} on the bus against {local} built in (±{}%)",
            tolerance * 100.0
        );
    }
    assert!(metric(&run, "feed_meas_pos_err_mm", "max") < 4.0);
    assert!(run["metrics"]["feed_true_pos_err_mm"]["rms"].is_null());
    assert!(metric(&reference, "feed_true_pos_err_mm", "rms") > 0.0);

    for name in ["tracker", "actuators", "winches"] {
        let r = role(&bus, name);
        assert_eq!(r["refused"], 0, "{bus}");
        assert_eq!(r["malformed"], 0, "{bus}");
        assert_eq!(r["queue_full"], 0, "{bus}");
        let offset = r["clock_offset_us"].as_f64().unwrap();
        let rtt = r["rtt_us"].as_f64().unwrap();
        assert!(
            (offset - 250_000.0).abs() <= rtt.max(1000.0),
            "{name}: estimated offset {offset} µs, round trip {rtt} µs"
        );
    }
    let age = &bus["tracker_age_at_use"];
    eprintln!(
        "TCP bus: tracker transport {}, age at use {age}",
        bus["tracker_transport"]
    );
    assert!(age["count"].as_u64().unwrap() > 5000, "{bus}");
    // The simulated tracker delivers 2 ms after it measures. A node publishes what its
    // step has just computed, the plant one period on, where the built-in loop reads it
    // a tick later: so 1 ms at least, plus the bus and the wait for the console's tick
    // (whose phase to the node's step differs from run to run: p50 1.83–2.46 ms here).
    let p50 = age["p50_us"].as_f64().unwrap();
    assert!((1000.0..5000.0).contains(&p50), "{bus}");
    assert_eq!(bus["outbox_dropped"], 0);
}

/// The test profile on a TLS bus at `endpoint`, as the computer whose identity is
/// `name` (`NAME.pem` and `NAME.key` in `dir`, beside `ca.pem`); written into `dir`.
fn tls_profile(dir: &Path, endpoint: &str, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(test_profile()).unwrap();
    let mut text: String = text
        .lines()
        .map(|l| match l.starts_with("console_endpoint") {
            true => format!("console_endpoint = \"{endpoint}\"\n"),
            false => format!("{l}\n"),
        })
        .collect();
    text += &format!(
        "\n[network.tls]\nca_certificate = \"ca.pem\"\ncertificate = \"{name}.pem\"\n\
         private_key = \"{name}.key\"\n"
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `feedtrack cert ARGS`, which must succeed.
fn cert(args: &[&str]) {
    let out = common::command_in(&[])
        .arg("cert")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "feedtrack cert {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A session on the bus as the computer of `profile`, which publishes leg readings
/// as that computer should not.
struct Forger {
    session: zenoh::Session,
    key: String,
}

impl Forger {
    fn open(profile: &Path) -> Forger {
        let config = feedtrack_profile::Profile::load(profile)
            .unwrap()
            .bus_config(None)
            .unwrap();
        let session = feedtrack_bus::bus::open(&config, feedtrack_bus::bus::Side::Node, None)
            .expect("a session");
        let key = feedtrack_bus::bus::Topic::Legs.key(&config.key_prefix);
        Forger { session, key }
    }

    /// Leg readings with the stream's `incarnation`, each `seq` of `seqs`, every leg
    /// at 0.75 m (0.1 m from where the legs are), 2 ms apart; how many were sent.
    fn leg_readings(&self, incarnation: u64, seqs: impl Iterator<Item = u64>) -> u64 {
        use feedtrack_bus::wire::{Body, Envelope, encode};
        use zenoh::Wait;
        let mut sent = 0;
        for seq in seqs {
            let body = Body::LegState {
                lengths_m: [0.75; 6],
                answers_tick: None,
                step: seq,
            };
            let sent_ns = feedtrack_rt::wall_clock::unix_ns();
            self.session
                .put(
                    &self.key,
                    encode(&Envelope::new(incarnation, seq, sent_ns, body)),
                )
                .wait()
                .unwrap();
            sent += 1;
            std::thread::sleep(Duration::from_millis(2));
        }
        sent
    }
}

/// On a bus with mutual TLS and access control (`feedtrack cert`'s identities): a
/// node with the tracker's certificate publishing leg readings with the actuators'
/// incarnation and sequence numbers is refused by the console's access control and
/// counted; the actuators' own certificate sending them a million numbers ahead is
/// refused by the freshness gate and counted; a node whose certificate another
/// authority signed never joins; a node whose certificate does not grant its role is
/// refused at its start. The run is unaffected: it completes as on a plain bus, and no
/// forged message reached the loop. Without the access control the tracker's forgeries
/// are taken (every leg 0.1 m off: a following-error fault); without the bound on the
/// sequence jump, the genuine readings after the jumped one are all stale and the
/// actuators' link is lost.
#[tokio::test]
async fn on_a_tls_bus_forged_jumped_and_foreign_messages_are_refused_counted_and_change_nothing() {
    let _one = SERIAL.lock().await;
    let ids = tempfile::tempdir().unwrap();
    let dir = ids.path();
    let d = dir.to_str().unwrap();
    cert(&[
        "--dir",
        d,
        "--console-host",
        "127.0.0.1",
        "--node",
        "plant=plant",
    ]);
    // Added later, signed by the same authority.
    cert(&[
        "--dir",
        d,
        "--node",
        "spy=tracker",
        "--node",
        "drives=actuators",
    ]);
    let strangers = tempfile::tempdir().unwrap();
    let sd = strangers.path().to_str().unwrap();
    cert(&["--dir", sd, "--node", "plant=plant"]);
    // The stranger trusts this machine's authority: only its own certificate is foreign.
    std::fs::copy(dir.join("ca.pem"), strangers.path().join("ca.pem")).unwrap();

    let endpoint = format!("quic/127.0.0.1:{}", free_port());
    let console_profile = tls_profile(dir, &endpoint, "console");
    let spy = tls_profile(dir, &endpoint, "spy");
    let drives = tls_profile(dir, &endpoint, "drives");
    let out = common::command_in(&[])
        .args(["node", "tracker", "--profile", drives.to_str().unwrap()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("does not grant tracker"),
        "{e}"
    );

    let node = Node::start_on(
        &[],
        "plant",
        &tls_profile(dir, &endpoint, "plant"),
        &endpoint,
        &[],
    );
    let stranger = Node::start_on(
        &[],
        "plant",
        &tls_profile(strangers.path(), &endpoint, "plant"),
        &endpoint,
        &["--sim-seed", "9"],
    );
    let server = Server::start(&[
        "--profile",
        console_profile.to_str().unwrap(),
        "--bus",
        &endpoint,
        "--sim-park",
        "paper-start",
    ]);
    let c = server.client();
    wait_for_devices(&c, &server).await;
    // The forgers connect while the machine is idle, and forge once it tracks, past the
    // start's transient (legs at their top speed: docs/PERFORMANCE.md, "Under stress").
    // On a thread of their own: Zenoh cannot run inside the test's tokio runtime.
    let (go, started) = std::sync::mpsc::channel::<(u64, u64)>();
    let forgers = std::thread::spawn(move || {
        let (spy, drives) = (Forger::open(&spy), Forger::open(&drives));
        let (incarnation, seq) = started.recv().unwrap();
        // The spy's numbers run ahead of the genuine ones (2.5 a millisecond against 1),
        // so without the access control they would be taken.
        let spied = spy.leg_readings(incarnation, (0..400).map(|i| seq + 100 + 5 * i));
        let jumped = drives.leg_readings(incarnation, (0..100).map(|i| seq + 1_000_000 + i));
        (spied, jumped)
    });
    let (code, body) = post_json(&c, &server, "observations", Some(&short_observation())).await;
    assert_eq!(code, 201, "{body}");
    let run_id = body["run_id"].as_u64().unwrap();
    wait_for_mode(&c, &server, "tracking", Duration::from_secs(30)).await;
    tokio::time::sleep(Duration::from_secs(2)).await;

    let bus = get_value(&c, &server, "bus").await;
    assert_eq!(bus["tls"], true, "{bus}");
    assert_eq!(bus["acl_refused"], 0, "{bus}");
    let legs = role(&bus, "actuators");
    let incarnation = legs["incarnation"].as_u64().unwrap();
    go.send((incarnation, legs["last_seq"].as_u64().unwrap()))
        .unwrap();
    while !forgers.is_finished() {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let (spy_sent, jumped_sent) = forgers.join().unwrap();

    let run = wait_for_run_end(&c, &server, run_id, Duration::from_secs(120)).await;
    // The access control's count is read once a second: wait for it to take in every
    // forgery sent (at most 10 s), then check it.
    let t0 = Instant::now();
    let mut bus = get_value(&c, &server, "bus").await;
    while bus["acl_refused"].as_u64() < Some(spy_sent) && t0.elapsed() < Duration::from_secs(10) {
        tokio::time::sleep(Duration::from_millis(200)).await;
        bus = get_value(&c, &server, "bus").await;
    }
    assert_eq!(
        run["outcome"],
        "completed",
        "{run}\n{bus}\n{}",
        node.log_text()
    );
    // Measured, not asserted: the cost of QUIC and the access control on the way.
    eprintln!(
        "QUIC bus: feed RMS {:.3} mm, max {:.3} mm; tracker transport {}, age at use {}",
        metric(&run, "feed_meas_pos_err_mm", "rms"),
        metric(&run, "feed_meas_pos_err_mm", "max"),
        bus["tracker_transport"],
        bus["tracker_age_at_use"]
    );
    let refused = bus["acl_refused"].as_u64().unwrap();
    eprintln!("access control refused {refused} of {spy_sent} forged messages");
    assert!(refused >= spy_sent, "{bus}");
    let legs = role(&bus, "actuators");
    assert_eq!(legs["jump_refused"], jumped_sent, "{bus}");
    assert_eq!(legs["incarnation"], incarnation, "{bus}");
    for name in ["tracker", "actuators", "winches"] {
        let r = role(&bus, name);
        // Nothing of the stranger's (another incarnation) reached a gate.
        assert_eq!(r["restart_refused"], 0, "{bus}");
        assert_eq!(r["restarts"], 0, "{bus}");
        assert_eq!(r["refused"], 0, "{bus}");
    }
    assert!(metric(&run, "feed_meas_pos_err_mm", "max") < 4.0, "{run}");
    let log = stranger.log_text();
    let still_trying = log.matches("not connected to the console").count();
    assert!(still_trying >= 1, "{log}");
    // Each of the stranger's "still trying" (every 5 s) follows attempts the console
    // refused (it retries at least every second), read after them: at least as many.
    let failed = get_value(&c, &server, "bus").await["handshakes_failed"]
        .as_u64()
        .unwrap();
    eprintln!("handshakes refused: {failed}, the stranger still trying {still_trying} times");
    assert!(failed >= still_trying as u64, "{failed} < {still_trying}");
}

#[tokio::test]
async fn the_built_in_simulator_has_no_bus_to_report() {
    let server = Server::start(&[]);
    let r = server.client().get(server.url("bus")).send().await.unwrap();
    assert_eq!(r.status(), 404);
    assert!(r.text().await.unwrap().contains("not on a bus"));
    let (_, health) = health_until(&server.client(), &server, 1, |code, _| code == 200).await;
    assert_eq!(health["bus"]["on_bus"], false, "{health}");
    assert_eq!(health["bus"]["links"], json!([]), "{health}");
}

#[tokio::test]
async fn a_killed_tracker_node_faults_the_run_and_a_restarted_one_is_taken_after_the_reset() {
    let _one = SERIAL.lock().await;
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    // One simulated machine serving the actuators and winches, and a tracker node with
    // its own copy of it (the same seed, moved by the same commands it hears).
    let plant = Node::start("actuators winches", &endpoint, &[]);
    let mut tracker = Node::start("tracker", &endpoint, &[]);
    let server = console(&endpoint);
    let c = server.client();
    wait_for_devices(&c, &server).await;
    let (_, health) = health_until(&c, &server, 1, |code, _| code == 200).await;
    for name in ["tracker", "actuators", "winches"] {
        assert_eq!(link(&health, name)["up"], true, "{health}");
    }
    let (code, body) = post_json(&c, &server, "observations", Some(&short_observation())).await;
    assert_eq!(code, 201, "{body}");
    // Into the track, past the settle.
    tokio::time::sleep(Duration::from_secs(7)).await;
    let st = get_value(&c, &server, "status").await;
    assert_eq!(
        st["mode"],
        "tracking",
        "{st}\n{}\n{}",
        plant.log_text(),
        tracker.log_text()
    );

    let killed = Instant::now();
    tracker.kill();
    let faulted = loop {
        let st = get_value(&c, &server, "status").await;
        if st["mode"] != "tracking" {
            break st;
        }
        assert!(killed.elapsed() < Duration::from_secs(2), "{st}");
        tokio::time::sleep(Duration::from_millis(2)).await;
    };
    let reaction = killed.elapsed();
    assert_eq!(faulted["mode"], "fault", "{faulted}");
    let reason = faulted["fault"].as_str().unwrap();
    assert!(
        reason.contains("cabin measurement") || reason.contains("tracker node"),
        "{reason}"
    );
    // The watchdog, and this poll's own HTTP round trip: measured, not asserted (a
    // host's stall of the virtual machine lengthens it without a fault of ours).
    eprintln!("fault seen {reaction:?} after the kill (watchdog {TEST_WATCHDOG_MS} ms): {reason}");
    // The loop has seen the link lost, so `/health` does at its next look: the lost
    // role named, the others still up.
    let (code, health) = health_until(&c, &server, 20, |code, _| code == 503).await;
    assert_eq!(code, 503, "{health}");
    assert_eq!(health["status"], "unhealthy", "{health}");
    let problems = health["problems"].to_string();
    assert!(problems.contains("the tracker link is lost"), "{health}");
    assert!(
        !problems.contains("actuators") && !problems.contains("winches"),
        "{health}"
    );
    assert_eq!(link(&health, "tracker")["up"], false, "{health}");
    assert_eq!(link(&health, "actuators")["up"], true, "{health}");
    // The alarm list follows the loop's events a moment later.
    let t0 = Instant::now();
    loop {
        let alarms = get_value(&c, &server, "alarms").await;
        if alarms["state"] == "fault" {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(2), "{alarms}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    // The controlled stop runs, then the reset waits for the tracker.
    tokio::time::sleep(Duration::from_secs(3)).await;
    let (code, body) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 409, "{body}");
    assert!(body.to_string().contains("persists"), "{body}");

    let tracker = Node::start("tracker", &endpoint, &[]);
    // Heard again: healthy, though the machine's fault still latches (the machine's, not
    // the service's). 200 polls: the new node's start-up, of a few seconds here.
    let (_, health) = health_until(&c, &server, 200, |code, _| code == 200).await;
    assert_eq!(link(&health, "tracker")["up"], true, "{health}");
    assert_eq!(health["loop"]["mode"], "fault", "{health}");
    // The new copy joined a machine under command: its cabin starts at rest where the
    // held cables hold it, as the actuators' copy hangs, not at the park pose metres
    // away, from which it would swing for many seconds while the legs chase it.
    assert!(
        tracker.log_text().contains("joins a machine under command"),
        "{}",
        tracker.log_text()
    );
    tokio::time::sleep(Duration::from_secs(5)).await;
    let t0 = Instant::now();
    loop {
        let (code, body) = post_json(&c, &server, "faults/reset", None).await;
        if code == 200 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "{code} {body}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    wait_for_mode(&c, &server, "idle", Duration::from_secs(2)).await;
    let bus = get_value(&c, &server, "bus").await;
    assert_eq!(role(&bus, "tracker")["restarts"], 1, "{bus}");
    let (code, body) = post_json(&c, &server, "observations", Some(&short_observation())).await;
    assert_eq!(code, 201, "{body}");
    tokio::time::sleep(Duration::from_secs(7)).await;
    let st = get_value(&c, &server, "status").await;
    assert_eq!(st["mode"], "tracking", "{st}");
    assert!(st["feed_meas_pos_err_mm"].as_f64().unwrap() < 4.0, "{st}");
}

/// `stress-ng` saturating both CPUs with normal-priority workers and writing with an
/// fsync after each write beside them; killed when dropped.
struct Stress(std::process::Child);

impl Stress {
    fn start() -> Stress {
        let child = std::process::Command::new("stress-ng")
            .args(["--cpu", "2", "--hdd", "1", "--hdd-opts", "fsync"])
            .args(["--hdd-bytes", "64M", "--timeout", "300s", "--quiet"])
            .spawn()
            .expect("stress-ng runs (Debian's package; `make stress-test` installs it)");
        Stress(child)
    }
}

impl Drop for Stress {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Tracks for 62 s with `stress-ng` beside the console and stops: every tick stored, in
/// order and without a gap, nothing dropped anywhere on the way; then an E-stop while
/// another process holds the database, under the same stress. Prints the loop's p99
/// lateness and the time to `estopped`.
///
/// The stress begins 1 s into the run, once the platform has taken up the cabin's error
/// at the start: in those first 0.2 s the legs run at their top speed, and on the bus
/// layout a 20–30 ms stall of this virtual machine (its host throttles it under full
/// load) leaves a leg behind its command past the following-error limit, a fault as a
/// real machine's would be (`docs/PERFORMANCE.md`, "Under stress").
async fn track_and_estop_under_stress(server: &Server, layout: &str) {
    let c = server.client();
    let (code, body) = post_json(
        &c,
        server,
        "observations",
        Some(&common::paper_observation()),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    let run = body["run_id"].as_u64().unwrap();
    wait_for_mode(&c, server, "tracking", Duration::from_secs(60)).await;
    tokio::time::sleep(Duration::from_secs(1)).await;
    let stress = Stress::start();
    tokio::time::sleep(Duration::from_secs(62)).await;
    let (code, body) = post_json(&c, server, "observations/stop", None).await;
    if code != 200 {
        // The loop's own words for why the run ended: the fault, and the alarms beside it.
        let status = get_value(&c, server, "status").await;
        let alarms = get_value(&c, server, "alarms").await;
        panic!("{layout}: the run did not go on under stress: {code} {body}; {status}; {alarms}");
    }
    wait_for_mode(&c, server, "idle", Duration::from_secs(60)).await;
    let t0 = Instant::now();
    let record = loop {
        let d = get_value(&c, server, &format!("runs/{run}")).await;
        if d["outcome"] != "running" {
            break d;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "{d}");
        tokio::time::sleep(Duration::from_millis(250)).await;
    };
    assert_eq!(record["outcome"], "stopped", "{layout}: {record}");
    let ticks = record["ticks"].as_i64().unwrap();
    assert!(ticks > 62_000, "{layout}: {ticks} ticks stored");
    let t_ms = common::tick_times_ms(&common::telemetry_csv(server, run).await);
    assert_eq!(
        t_ms.len() as i64,
        ticks,
        "{layout}: one row per stored tick"
    );
    assert_eq!(
        t_ms.last().unwrap() - t_ms[0] + 1,
        ticks,
        "{layout}: rows = span / period + 1"
    );
    assert!(
        t_ms.windows(2).all(|w| w[1] - w[0] == 1),
        "{layout}: a gap in t_s"
    );
    let metrics = common::metrics_text(server).await;
    let value = |name: &str| common::metric_value(&metrics, name);
    for dropped in [
        "feedtrack_telemetry_dropped_total",
        "feedtrack_events_dropped_total",
        "feedtrack_recorder_samples_dropped_total",
        "feedtrack_recorder_chunks_failed_total",
    ] {
        assert_eq!(value(dropped), 0.0, "{layout}: {dropped}");
    }
    let p99_ms = 1e3 * value("feedtrack_loop_lateness_seconds{quantile=\"0.99\"}");
    let missed = value("feedtrack_loop_missed_deadlines_total");
    eprintln!(
        "{layout} under stress-ng: {ticks} ticks stored without a gap; loop lateness p99 {p99_ms:.3} ms, {missed} missed deadlines"
    );

    // E-stop, under the same stress, with the database held by another process.
    let (code, body) = post_json(
        &c,
        server,
        "observations",
        Some(&common::paper_observation()),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    wait_for_mode(&c, server, "tracking", Duration::from_secs(60)).await;
    let lock = feedtrack_testkit::sqlite_lock::ExclusiveLock::take(&server.db);
    let sent = Instant::now();
    let (code, body) = post_json(&c, server, "estop", None).await;
    let answered = sent.elapsed();
    assert_eq!(code, 200, "{layout}: {body}");
    let status = get_value(&c, server, "status").await;
    assert_eq!(status["mode"], "estopped", "{layout}: {status}");
    eprintln!(
        "{layout} under stress-ng, database held: E-stop answered in {:.1} ms, the loop e-stopped",
        answered.as_secs_f64() * 1e3
    );
    lock.release();
    drop(stress);
}

#[tokio::test]
#[ignore = "60 s under stress-ng: `make stress-test` runs it on its own"]
async fn under_stress_the_built_in_simulator_stores_every_tick_and_estops() {
    let _one = SERIAL.lock().await;
    let server = Server::start(&["--sim-park", "paper-start"]);
    track_and_estop_under_stress(&server, "built-in simulator").await;
}

#[tokio::test]
#[ignore = "60 s under stress-ng: `make stress-test` runs it on its own"]
async fn under_stress_the_bus_layout_stores_every_tick_and_estops() {
    let _one = SERIAL.lock().await;
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let node = Node::start("plant", &endpoint, &[]);
    let server = console(&endpoint);
    wait_for_devices(&server.client(), &server).await;
    track_and_estop_under_stress(&server, "bus layout").await;
    drop(node);
}
