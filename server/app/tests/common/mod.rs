//! The real `feedtrack serve` binary on a free loopback port, for the end-to-end tests.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// A running service; killed when dropped.
pub struct Server {
    /// The process.
    pub child: Child,
    /// `http://127.0.0.1:PORT/api/v1/`, as the service printed it.
    pub base: String,
}

impl Server {
    /// Starts `feedtrack serve --listen 127.0.0.1:0` with `args` and waits for its address.
    /// Without a `--db` in `args` the run database is a fresh file of its own.
    pub fn start(args: &[&str]) -> Server {
        let mut command = Command::new(env!("CARGO_BIN_EXE_feedtrack"));
        command
            .args(["serve", "--listen", "127.0.0.1:0"])
            .args(args);
        if !args.contains(&"--db") {
            static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
            let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let db =
                std::env::temp_dir().join(format!("feedtrack-test-{}-{n}.db", std::process::id()));
            for suffix in ["", "-wal", "-shm"] {
                let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
            }
            command.arg("--db").arg(db);
        }
        let mut child = command
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("the binary starts");
        let mut line = String::new();
        BufReader::new(child.stdout.as_mut().unwrap())
            .read_line(&mut line)
            .unwrap();
        let start = line
            .find("http://")
            .unwrap_or_else(|| panic!("no address in {line:?}"));
        // The service prints its root (the dashboard); the API is under /api/v1/.
        let root = line[start..].split_whitespace().next().unwrap();
        let base = format!("{}/api/v1/", root.trim_end_matches('/'));
        Server { child, base }
    }

    /// The service's root URL, where the dashboard is.
    pub fn root(&self) -> String {
        self.base.trim_end_matches("api/v1/").to_string()
    }

    /// The URL of `path` under `/api/v1/`.
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// SIGTERM, and the exit status must be success.
    pub fn terminate(mut self) {
        let pid = self.child.id().to_string();
        assert!(
            Command::new("kill")
                .args(["-TERM", &pid])
                .status()
                .unwrap()
                .success()
        );
        assert!(self.child.wait().unwrap().success());
    }

    /// SIGKILL: a crash.
    pub fn kill(mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
