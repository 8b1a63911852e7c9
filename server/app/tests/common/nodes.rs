//! Device nodes (`feedtrack node`) as processes of their own, for the distributed tests.

use std::process::{Child, Stdio};

/// The profile whose drivers are on the bus (and whose `[sim]` the nodes simulate).
pub const ZENOH_PROFILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../profiles/sim-50m-zenoh.toml"
);

/// Watchdog times of the tests' profile, ms.
pub const TEST_WATCHDOG_MS: f64 = 100.0;

/// [`ZENOH_PROFILE`] with the tracker and link watchdogs at [`TEST_WATCHDOG_MS`]: the
/// test machine's two virtual CPUs, shared by the console, its nodes and the test, stall
/// for up to about 50 ms at times (the console loop's worst lateness in these runs:
/// 47 ms), which a 50 ms watchdog would take for a lost device. The accuracy checks
/// are the same.
pub fn test_profile() -> std::path::PathBuf {
    // Written once per test process: every node and console of the process reads it,
    // and a rewrite while one of them reads would show it an empty file.
    static PATH: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    PATH.get_or_init(write_test_profile).clone()
}

fn write_test_profile() -> std::path::PathBuf {
    let text = std::fs::read_to_string(ZENOH_PROFILE).unwrap();
    let mut changed = 0;
    let text: String = text
        .lines()
        .map(|line| {
            for key in ["tracker_timeout_ms", "link_timeout_ms"] {
                if line.starts_with(key) {
                    changed += 1;
                    return format!("{key} = {TEST_WATCHDOG_MS}\n");
                }
            }
            // For the comparison in docs/PERFORMANCE.md, not for a test.
            if line.starts_with("compensate_leg_lag")
                && std::env::var("FEEDTRACK_TEST_LEG_LAG").is_ok_and(|v| v == "off")
            {
                return "compensate_leg_lag = false\n".into();
            }
            format!("{line}\n")
        })
        .collect();
    assert_eq!(changed, 2, "both watchdog keys are in {ZENOH_PROFILE}");
    let path =
        std::env::temp_dir().join(format!("feedtrack-test-{}-zenoh.toml", std::process::id()));
    let partial = path.with_extension("toml.partial");
    std::fs::write(&partial, text).unwrap();
    std::fs::rename(&partial, &path).unwrap();
    path
}

/// A free TCP port on loopback (free when asked; the bus binds it a moment later).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A running node; killed when dropped.
pub struct Node {
    /// The process.
    pub child: Child,
    /// Where its log goes.
    pub log: std::path::PathBuf,
}

impl Node {
    /// `feedtrack node KIND... --profile test_profile() --bus ENDPOINT --sim-park paper-start
    /// ARGS` (SCHED_FIFO where permitted), optionally behind `prefix` (e.g. `ip netns exec NS`).
    pub fn start_in(prefix: &[&str], kind: &str, endpoint: &str, args: &[&str]) -> Node {
        Self::start_on(prefix, kind, &test_profile(), endpoint, args)
    }

    /// As [`Node::start_in`] on `profile`.
    pub fn start_on(
        prefix: &[&str],
        kind: &str,
        profile: &std::path::Path,
        endpoint: &str,
        args: &[&str],
    ) -> Node {
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let log = std::env::temp_dir().join(format!(
            "feedtrack-node-{}-{}-{n}.log",
            std::process::id(),
            kind.replace(' ', "-")
        ));
        let child = super::command_in(prefix)
            .arg("node")
            .args(kind.split_whitespace())
            .arg("--profile")
            .arg(profile)
            .args(["--bus", endpoint])
            .args(["--sim-park", "paper-start"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("the binary starts");
        Node { child, log }
    }

    /// As [`Node::start_in`] on this network.
    pub fn start(kind: &str, endpoint: &str, args: &[&str]) -> Node {
        Self::start_in(&[], kind, endpoint, args)
    }

    /// SIGKILL: the computer dies or its cable is pulled.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Its log so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        self.kill();
    }
}
