//! The bus's mutual TLS and access control over loopback, with real Zenoh sessions:
//! the console's and nodes' as `bus::open` makes them, from `feedtrack cert`'s files.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use feedtrack_bus::bus::{self, Side, Topic};
use feedtrack_bus::tls;
use feedtrack_profile::{BusConfig, BusTls, ClockMode};
use feedtrack_rt::drivers::Role;
use zenoh::Wait;

const PREFIX: &str = "ft-tls-test";

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

fn config(endpoint: &str, dir: &Path, name: &str) -> BusConfig {
    BusConfig {
        key_prefix: PREFIX.into(),
        console_endpoint: endpoint.into(),
        link_timeout_s: 0.1,
        ping_interval_s: 0.1,
        clock: ClockMode::Estimate,
        startup_timeout_s: 1.0,
        compensate_leg_lag: true,
        command_playout_s: 1e-3,
        max_stream_rate_hz: 4000.0,
        tls: Some(BusTls {
            ca_certificate: dir.join("ca.pem"),
            certificate: dir.join(format!("{name}.pem")),
            private_key: dir.join(format!("{name}.key")),
        }),
    }
}

/// Puts `n` messages on `topic` from `session`, 2 ms apart.
fn put(session: &zenoh::Session, topic: Topic, n: usize) {
    for i in 0..n {
        session
            .put(topic.key(PREFIX), format!("message {i}"))
            .wait()
            .expect("a put");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Waits until `done` or 10 s.
fn wait_until(what: &str, done: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(t0.elapsed() < Duration::from_secs(10), "never: {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_node_puts_only_its_roles_streams_and_another_authoritys_node_cannot_join() {
    // The console's refused handshakes counted as `feedtrack serve` counts them.
    {
        use tracing_subscriber::prelude::*;
        tracing_subscriber::registry()
            .with(
                tls::HandshakeFailures.with_filter(tracing_subscriber::filter::filter_fn(
                    tls::is_handshake_failure,
                )),
            )
            .init();
    }
    let dir = tempfile::tempdir().unwrap();
    tls::make(
        dir.path(),
        &["127.0.0.1".into()],
        &[
            ("drives".into(), vec![Role::Actuators, Role::Winches]),
            ("tracker".into(), vec![Role::Tracker]),
        ],
    )
    .unwrap();
    let stranger = tempfile::tempdir().unwrap();
    tls::make(
        stranger.path(),
        &[],
        &[("plant".into(), Role::ALL.to_vec())],
    )
    .unwrap();
    // The stranger's node trusts this machine's authority, so only its own certificate
    // is wrong.
    std::fs::copy(dir.path().join("ca.pem"), stranger.path().join("ca.pem")).unwrap();

    let endpoint = format!("quic/127.0.0.1:{}", free_port());
    let console = bus::open(
        &config(&endpoint, dir.path(), "console"),
        Side::Console,
        None,
    )
    .expect("the console listens");
    // Every message on the leg stream, decodable or not, is counted as heard.
    let heard = Arc::new(AtomicU64::new(0));
    let _legs = bus::subscribe(&console, PREFIX, Topic::Legs, heard.clone(), |_, _| {})
        .expect("a subscription");
    let refused = || tls::refused_by_access_control(&console).expect("the console's counts");
    assert_eq!(refused(), 0);

    // The actuators' node: its leg readings arrive.
    let drives = bus::open(&config(&endpoint, dir.path(), "drives"), Side::Node, None).unwrap();
    wait_until("the actuators' first leg messages", || {
        put(&drives, Topic::Legs, 5);
        heard.load(Ordering::Relaxed) > 0
    });
    let genuine = heard.load(Ordering::Relaxed);
    eprintln!(
        "heard {genuine} genuine leg messages; refused {}",
        refused()
    );
    assert_eq!(refused(), 0, "nothing of the actuators' own was refused");

    // The tracker's node puts leg readings: refused by the console, counted.
    let tracker = bus::open(&config(&endpoint, dir.path(), "tracker"), Side::Node, None).unwrap();
    let before = refused();
    wait_until("the tracker's forged leg messages refused", || {
        put(&tracker, Topic::Legs, 20);
        refused() >= before + 20
    });
    assert_eq!(
        heard.load(Ordering::Relaxed),
        genuine,
        "no forged leg message reached the console's subscriber"
    );
    eprintln!("refused {} forged leg messages", refused() - before);

    // A node whose certificate another authority signed never joins: its session
    // keeps trying to connect, refused in every handshake, and never opens.
    let outsider_dir = stranger.path().to_path_buf();
    let (opened_tx, opened_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let session = bus::open(&config(&endpoint, &outsider_dir, "plant"), Side::Node, None);
        if let Ok(s) = &session {
            put(s, Topic::Legs, 200);
        }
        let _ = opened_tx.send(session.is_ok());
    });
    // Three of its attempts refused by the console, and still not open.
    wait_until("three of the outsider's handshakes refused", || {
        tls::handshakes_failed() >= 3
    });
    assert!(
        opened_rx.try_recv().is_err(),
        "the outsider's session opened"
    );
    assert_eq!(
        heard.load(Ordering::Relaxed),
        genuine,
        "the outsider was heard"
    );
    // And the genuine node is still heard.
    wait_until("the actuators heard again", || {
        put(&drives, Topic::Legs, 5);
        heard.load(Ordering::Relaxed) > genuine
    });
}
