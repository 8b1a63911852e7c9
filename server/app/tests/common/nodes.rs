//! Device nodes (`feedtrack node`) as processes of their own, for the distributed tests.

use std::process::{Child, Command, Stdio};

/// The profile whose drivers are on the bus (and whose `[sim]` the nodes simulate).
pub const ZENOH_PROFILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../profiles/sim-50m-zenoh.toml"
);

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
    /// `feedtrack node KIND... --profile ZENOH_PROFILE --bus ENDPOINT --sim-park paper-start
    /// ARGS` (SCHED_FIFO where permitted), optionally behind `prefix` (e.g. `ip netns exec NS`).
    pub fn start_in(prefix: &[&str], kind: &str, endpoint: &str, args: &[&str]) -> Node {
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let log = std::env::temp_dir().join(format!(
            "feedtrack-node-{}-{}-{n}.log",
            std::process::id(),
            kind.replace(' ', "-")
        ));
        let bin = env!("CARGO_BIN_EXE_feedtrack");
        let mut command = match prefix.split_first() {
            Some((first, rest)) => {
                let mut c = Command::new(first);
                c.args(rest).arg(bin);
                c
            }
            None => Command::new(bin),
        };
        let child = command
            .arg("node")
            .args(kind.split_whitespace())
            .args(["--profile", ZENOH_PROFILE, "--bus", endpoint])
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
