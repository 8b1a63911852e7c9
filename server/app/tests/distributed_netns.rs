//! The console and the plant node in network namespaces of their own, joined through a
//! third by two veth pairs, with a relay in the middle that holds every byte 2 ms ±
//! 0.5 ms each way (this machine's kernel has no `netem`). The test makes the
//! namespaces itself with iproute2; every address lives only inside them. The feed
//! error must stay within the specification (RMS < 4 mm) with the delay as without.
//!
//! Namespaces need root (CAP_NET_ADMIN). Where they cannot be made the test says so
//! and skips, unless `FEEDTRACK_REQUIRE_NETNS=1` (CI), where that is a failure.

mod common;

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::nodes::{Node, test_profile};
use common::{Server, get_value, post_json};
use serde_json::{Value, json};

const CONSOLE_ADDR: &str = "10.77.1.2";
const RELAY_ADDR: &str = "10.77.2.1";

fn ip(args: &[&str]) -> Result<(), String> {
    let out = std::process::Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip {}: {e}", args.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// Three namespaces — console, wan (the relay), node — deleted when dropped.
struct Namespaces {
    console: String,
    wan: String,
    node: String,
}

impl Namespaces {
    fn make() -> Result<Self, String> {
        let pid = std::process::id();
        let ns = Namespaces {
            console: format!("ftc-{pid}"),
            wan: format!("ftw-{pid}"),
            node: format!("ftn-{pid}"),
        };
        for name in [&ns.console, &ns.wan, &ns.node] {
            ip(&["netns", "add", name])?;
            ip(&["-n", name, "link", "set", "lo", "up"])?;
        }
        let (c, w, n) = (ns.console.as_str(), ns.wan.as_str(), ns.node.as_str());
        ip(&[
            "-n", c, "link", "add", "c0", "type", "veth", "peer", "name", "w0", "netns", w,
        ])?;
        ip(&[
            "-n", n, "link", "add", "n0", "type", "veth", "peer", "name", "w1", "netns", w,
        ])?;
        for (space, dev, addr) in [
            (c, "c0", "10.77.1.2/24"),
            (w, "w0", "10.77.1.1/24"),
            (w, "w1", "10.77.2.1/24"),
            (n, "n0", "10.77.2.2/24"),
        ] {
            ip(&["-n", space, "addr", "add", addr, "dev", dev])?;
            ip(&["-n", space, "link", "set", dev, "up"])?;
        }
        Ok(ns)
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for name in [&self.console, &self.wan, &self.node] {
            let _ = ip(&["netns", "del", name]);
        }
    }
}

/// Moves the calling thread into namespace `name`: the sockets it makes from now on
/// are there.
fn enter(name: &str) {
    let file = std::fs::File::open(format!("/var/run/netns/{name}")).unwrap();
    use std::os::fd::AsRawFd;
    // SAFETY: setns on a valid namespace file descriptor changes only this thread.
    let r = unsafe { libc::setns(file.as_raw_fd(), libc::CLONE_NEWNET) };
    assert_eq!(r, 0, "setns {name}: {}", std::io::Error::last_os_error());
}

/// How long the relay holds a byte: `base` ± `jitter`, uniform, in order (a chunk
/// never overtakes the one before it).
#[derive(Clone, Copy)]
struct Delay {
    base: Duration,
    jitter: Duration,
}

/// One direction of the relay: read, stamp, hand to a writer that waits until each
/// chunk's time.
fn pump(mut from: TcpStream, mut to: TcpStream, delay: Delay, seed: u64, stop: Arc<AtomicBool>) {
    let (tx, rx) = std::sync::mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::spawn(move || {
        while let Ok((at, chunk)) = rx.recv() {
            let now = Instant::now();
            if at > now {
                std::thread::sleep(at - now);
            }
            if to.write_all(&chunk).is_err() {
                break;
            }
        }
        let _ = to.shutdown(std::net::Shutdown::Both);
    });
    let mut state = seed | 1;
    let mut last = Instant::now();
    let mut buf = vec![0u8; 65536];
    while !stop.load(Ordering::Relaxed) {
        let n = match from.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => n,
        };
        // xorshift: a uniform draw in [-1, 1).
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let u = (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        let hold = delay.base.as_secs_f64() + u * delay.jitter.as_secs_f64();
        let at = (Instant::now() + Duration::from_secs_f64(hold.max(0.0))).max(last);
        last = at;
        if tx.send((at, buf[..n].to_vec())).is_err() {
            break;
        }
    }
}

/// The relay in the wan namespace: `RELAY_ADDR:port + 1` to the console's bus endpoint
/// `CONSOLE_ADDR:port`.
fn start_relay(wan: &str, port: u16, delay: Delay, stop: Arc<AtomicBool>) {
    let wan = wan.to_string();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        enter(&wan);
        let listener = TcpListener::bind((RELAY_ADDR, port + 1)).unwrap();
        listener.set_nonblocking(true).unwrap();
        ready_tx.send(()).unwrap();
        let mut n = 0u64;
        while !stop.load(Ordering::Relaxed) {
            match listener.accept() {
                Ok((inbound, _)) => {
                    inbound.set_nonblocking(false).unwrap();
                    let Ok(outbound) = TcpStream::connect((CONSOLE_ADDR, port)) else {
                        continue;
                    };
                    for s in [&inbound, &outbound] {
                        s.set_nodelay(true).unwrap();
                    }
                    n += 1;
                    let (a, b) = (inbound.try_clone().unwrap(), outbound.try_clone().unwrap());
                    let (s1, s2) = (stop.clone(), stop.clone());
                    std::thread::spawn(move || pump(inbound, outbound, delay, 2 * n, s1));
                    std::thread::spawn(move || pump(b, a, delay, 2 * n + 1, s2));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
    });
    ready_rx.recv().unwrap();
}

/// The paper's track from its start for half a degree of hour angle at 5 mm/s.
fn short_observation() -> Value {
    json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0,
        "hour_angle_end_deg": -7.5, "feed_speed_mm_s": 5.0})
}

/// What one run through the namespaces measured.
#[derive(Debug)]
struct Figures {
    outcome: String,
    feed_rms_mm: f64,
    feed_max_mm: f64,
    age_p50_us: f64,
    age_p99_us: f64,
    rtt_us: f64,
}

/// The console (in its namespace, on this thread's runtime) and the plant node behind
/// the relay; one observation to its end.
fn run_through(ns: &Namespaces, port: u16, delay: Delay) -> Figures {
    let stop = Arc::new(AtomicBool::new(false));
    start_relay(&ns.wan, port, delay, stop.clone());
    let console_ns = ns.console.clone();
    let node_ns = ns.node.clone();
    let figures = std::thread::spawn(move || {
        enter(&console_ns);
        let profile = test_profile();
        let bus = format!("tcp/{CONSOLE_ADDR}:{port}");
        let relay = format!("tcp/{RELAY_ADDR}:{}", port + 1);
        let node = Node::start_in(&["ip", "netns", "exec", &node_ns], "plant", &relay, &[]);
        let server = Server::start_in(
            &["ip", "netns", "exec", &console_ns],
            "127.0.0.1:0",
            &[
                "--profile",
                profile.to_str().unwrap(),
                "--bus",
                &bus,
                "--sim-park",
                "paper-start",
            ],
            true,
        );
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap()
            .block_on(async move {
                let c = server.client();
                let t0 = Instant::now();
                loop {
                    let bus = get_value(&c, &server, "bus").await;
                    let heard = bus["roles"].as_array().unwrap().iter().all(|r| {
                        r["silent_ms"].as_f64().is_some_and(|ms| ms < 100.0)
                            && !r["clock_offset_us"].is_null()
                    });
                    if heard {
                        break;
                    }
                    assert!(t0.elapsed() < Duration::from_secs(15), "{bus}");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
                let (code, body) =
                    post_json(&c, &server, "observations", Some(&short_observation())).await;
                assert_eq!(code, 201, "{body}");
                let id = body["run_id"].as_u64().unwrap();
                let t0 = Instant::now();
                let run = loop {
                    let d = get_value(&c, &server, &format!("runs/{id}")).await;
                    if d["outcome"] != "running" {
                        break d;
                    }
                    assert!(t0.elapsed() < Duration::from_secs(120), "{d}");
                    tokio::time::sleep(Duration::from_millis(250)).await;
                };
                let bus = get_value(&c, &server, "bus").await;
                let m = &run["metrics"]["feed_meas_pos_err_mm"];
                let tracker = &bus["roles"][0];
                assert_eq!(tracker["role"], "tracker");
                let figures = Figures {
                    outcome: run["outcome"].as_str().unwrap().to_string(),
                    feed_rms_mm: m["rms"].as_f64().unwrap_or(f64::NAN),
                    feed_max_mm: m["max"].as_f64().unwrap_or(f64::NAN),
                    age_p50_us: bus["tracker_age_at_use"]["p50_us"].as_f64().unwrap(),
                    age_p99_us: bus["tracker_age_at_use"]["p99_us"].as_f64().unwrap(),
                    rtt_us: tracker["rtt_us"].as_f64().unwrap(),
                };
                assert_eq!(
                    figures.outcome,
                    "completed",
                    "{run}\n{bus}\n{}",
                    node.log_text()
                );
                drop(server);
                drop(node);
                figures
            })
    })
    .join()
    .unwrap();
    stop.store(true, Ordering::Relaxed);
    figures
}

#[test]
fn the_feed_stays_within_specification_through_namespaces_with_a_2_ms_delay() {
    let ns = match Namespaces::make() {
        Ok(ns) => ns,
        Err(e) => {
            let required = std::env::var("FEEDTRACK_REQUIRE_NETNS").is_ok_and(|v| v == "1");
            assert!(!required, "network namespaces are required here: {e}");
            eprintln!("SKIPPED: network namespaces cannot be made on this machine: {e}");
            return;
        }
    };
    let none = run_through(
        &ns,
        7447,
        Delay {
            base: Duration::ZERO,
            jitter: Duration::ZERO,
        },
    );
    let delayed = run_through(
        &ns,
        7457,
        Delay {
            base: Duration::from_micros(2000),
            jitter: Duration::from_micros(500),
        },
    );
    eprintln!("through the namespaces, no added delay: {none:?}");
    eprintln!("through the namespaces, 2 ms ± 0.5 ms each way: {delayed:?}");
    for f in [&none, &delayed] {
        assert!(f.feed_rms_mm < 4.0 && f.feed_max_mm < 4.0, "{f:?}");
        // Well inside the tracker watchdog.
        assert!(f.age_p99_us < 25_000.0, "{f:?}");
    }
    // The delay shows where it should: in the round trip and the samples' age.
    assert!(
        delayed.rtt_us > none.rtt_us + 3000.0,
        "{none:?} {delayed:?}"
    );
    assert!(
        delayed.age_p50_us > none.age_p50_us + 1500.0,
        "{none:?} {delayed:?}"
    );
}
