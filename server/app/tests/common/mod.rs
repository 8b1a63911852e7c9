//! The real `feedtrack serve` binary on a free loopback port, for the end-to-end tests.

#![allow(dead_code)]

pub mod nodes;

use std::process::{Child, Command, Stdio};

/// A running service; killed when dropped.
pub struct Server {
    /// The process.
    pub child: Child,
    /// `http://127.0.0.1:PORT/api/v1/`, as the service printed it.
    pub base: String,
    /// The admin token every helper signs in with (`None` with `--auth off`): the
    /// first start's, or one made with `feedtrack token add` on a database that has some.
    pub token: Option<String>,
    /// The run database.
    pub db: std::path::PathBuf,
    /// The lines the service printed after its address (sign-in notice).
    pub notice: String,
}

/// The admin token the helpers sign in with, per database file.
static TOKENS_BY_DB: std::sync::Mutex<std::collections::BTreeMap<std::path::PathBuf, String>> =
    std::sync::Mutex::new(std::collections::BTreeMap::new());

/// `feedtrack token add --role ROLE --name NAME --db DB`: the token it prints.
pub fn token_add(db: &std::path::Path, role: &str, name: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(["token", "add", "--role", role, "--name", name, "--db"])
        .arg(db)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "token add: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

/// The binary as a command, behind `prefix` if any (e.g. `ip netns exec NS`).
pub fn command_in(prefix: &[&str]) -> Command {
    let bin = env!("CARGO_BIN_EXE_feedtrack");
    match prefix.split_first() {
        Some((first, rest)) => {
            let mut c = Command::new(first);
            c.args(rest).arg(bin);
            c
        }
        None => Command::new(bin),
    }
}

/// A directory of this test process's own named `name`, removed if a run left it.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("feedtrack-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A fresh database file name of this test process's own.
pub fn fresh_db() -> std::path::PathBuf {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let db = std::env::temp_dir().join(format!("feedtrack-test-{}-{n}.db", std::process::id()));
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
    }
    db
}

/// One HTTP/1.1 request on a plain socket, for set-up in the synchronous `start`: the
/// status code.
fn raw_request(root: &str, method: &str, path: &str, token: &str) -> u16 {
    feedtrack_testkit::signin::exchange(
        root,
        method,
        path,
        &format!("Authorization: Bearer {token}\r\n"),
        "",
    )
    .0
}

/// `POST /api/v1/session/first-admin` with `code`, as the dashboard sends it: the status
/// and the answer's JSON body.
pub fn trade_sign_in_code(root: &str, code: &str) -> (u16, serde_json::Value) {
    let (status, answer) = feedtrack_testkit::signin::trade_sign_in_code(root, code);
    (
        status,
        serde_json::from_str(&answer).unwrap_or(serde_json::Value::Null),
    )
}

/// How [`Server::start_as`] signs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SignIn {
    /// Not at all.
    No,
    /// As an admin.
    Yes,
    /// As an admin that then takes the command lease.
    WithLease,
}

impl Server {
    /// Starts `feedtrack serve --listen 127.0.0.1:0` with `args` and waits for its address.
    /// Without a `--db` in `args` the run database is a fresh file of its own. The
    /// helpers sign in as an admin that holds the command lease, through the real path:
    /// the printed sign-in URL's code traded for the token (or `token add`), then
    /// `POST /lease`.
    pub fn start(args: &[&str]) -> Server {
        Self::start_with(args, true)
    }

    /// [`Server::start`] signed in as nobody: a first start's sign-in code is left
    /// unused (in [`Server::notice`]), and no token is made.
    pub fn start_signed_out(args: &[&str]) -> Server {
        Self::start_as(&[], "127.0.0.1:0", args, SignIn::No)
    }

    /// [`Server::start`], optionally without taking the lease.
    pub fn start_with(args: &[&str], take_lease: bool) -> Server {
        Self::start_in(&[], "127.0.0.1:0", args, take_lease)
    }

    /// [`Server::start_with`] behind `prefix` (e.g. `ip netns exec NS`), listening on
    /// `listen`.
    pub fn start_in(prefix: &[&str], listen: &str, args: &[&str], take_lease: bool) -> Server {
        let sign_in = if take_lease {
            SignIn::WithLease
        } else {
            SignIn::Yes
        };
        Self::start_as(prefix, listen, args, sign_in)
    }

    fn start_as(prefix: &[&str], listen: &str, args: &[&str], sign_in: SignIn) -> Server {
        let mut command = command_in(prefix);
        command.args(["serve", "--listen", listen]).args(args);
        let db = match args.iter().position(|a| *a == "--db") {
            Some(i) => std::path::PathBuf::from(args[i + 1]),
            None => {
                let db = fresh_db();
                command.arg("--db").arg(&db);
                db
            }
        };
        command.stderr(Stdio::null());
        let mut started =
            feedtrack_testkit::console::start(command).unwrap_or_else(|e| panic!("{e}"));
        let token = if started.notice.contains("AUTH OFF") || sign_in == SignIn::No {
            None
        } else if let Some(token) = started.sign_in().unwrap_or_else(|e| panic!("{e}")) {
            Some(token)
        } else {
            // A restart on a database this process made a token for keeps using it, so
            // clients made before the restart stay signed in (and hold the new lease).
            let mut known = TOKENS_BY_DB.lock().unwrap();
            let token = known.entry(db.clone()).or_insert_with(|| {
                static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
                let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                token_add(
                    &db,
                    "admin",
                    &format!("tests-admin-{}-{n}", std::process::id()),
                )
            });
            Some(token.clone())
        };
        if let Some(t) = &token {
            TOKENS_BY_DB.lock().unwrap().insert(db.clone(), t.clone());
        }
        if let (Some(t), SignIn::WithLease) = (&token, sign_in) {
            assert_eq!(raw_request(&started.root, "POST", "/api/v1/lease", t), 200);
        }
        Server {
            base: started.api_base(),
            child: started.child,
            token,
            db,
            notice: started.notice,
        }
    }

    /// The service's root URL, where the dashboard is.
    pub fn root(&self) -> String {
        self.base.trim_end_matches("api/v1/").to_string()
    }

    /// `HOST:PORT`, for a raw TCP connection to the service.
    pub fn authority(&self) -> String {
        self.root()
            .trim_start_matches("http://")
            .trim_end_matches('/')
            .to_string()
    }

    /// The URL of `path` under `/api/v1/`.
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// An HTTP client for this service, signed in with the helpers' admin token: every
    /// request a test makes goes through one.
    pub fn client(&self) -> reqwest::Client {
        client_with(self.token.as_deref())
    }

    /// The `ws://` URL of the live stream, carrying the token as a browser does.
    pub fn stream_url(&self) -> String {
        let url = self.url("stream").replacen("http://", "ws://", 1);
        match &self.token {
            Some(t) => format!("{url}?access_token={t}"),
            None => url,
        }
    }

    /// Opens the live stream.
    pub async fn connect_stream(
        &self,
    ) -> tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>
    {
        tokio_tungstenite::connect_async(self.stream_url())
            .await
            .expect("the stream opens")
            .0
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

/// An HTTP client that sends `token` (if any) as a bearer token on every request.
pub fn client_with(token: Option<&str>) -> reqwest::Client {
    let mut headers = reqwest::header::HeaderMap::new();
    if let Some(t) = token {
        headers.insert(
            reqwest::header::AUTHORIZATION,
            format!("Bearer {t}").parse().unwrap(),
        );
    }
    reqwest::Client::builder()
        .default_headers(headers)
        .build()
        .unwrap()
}

/// The settings part of a `GET /gains` body: what `PUT /gains` takes.
pub fn settings_of(gains: &serde_json::Value) -> serde_json::Value {
    let mut s = gains.clone();
    s.as_object_mut().expect("a JSON object").remove("current");
    s
}

/// `POST path` (under `/api/v1/`) with an optional JSON body: the status and the JSON
/// answer (`null` when there is none).
pub async fn post_json(
    c: &reqwest::Client,
    s: &Server,
    path: &str,
    body: Option<&serde_json::Value>,
) -> (u16, serde_json::Value) {
    let mut r = c.post(s.url(path));
    if let Some(b) = body {
        r = r.json(b);
    }
    let response = r.send().await.unwrap();
    let code = response.status().as_u16();
    let text = response.text().await.unwrap();
    (
        code,
        serde_json::from_str(&text).unwrap_or(serde_json::Value::Null),
    )
}

/// `PUT path` with a raw body sent as JSON: the status and the JSON answer.
pub async fn put_raw(
    c: &reqwest::Client,
    s: &Server,
    path: &str,
    body: &str,
) -> (u16, serde_json::Value) {
    let response = c
        .put(s.url(path))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    let code = response.status().as_u16();
    let text = response.text().await.unwrap();
    (
        code,
        serde_json::from_str(&text).unwrap_or(serde_json::Value::Null),
    )
}

/// `GET path` as JSON.
pub async fn get_value(c: &reqwest::Client, s: &Server, path: &str) -> serde_json::Value {
    c.get(s.url(path))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// Polls `GET /status` until its mode is `mode`; panics after `within`.
pub async fn wait_for_mode(
    c: &reqwest::Client,
    s: &Server,
    mode: &str,
    within: std::time::Duration,
) -> serde_json::Value {
    let t0 = std::time::Instant::now();
    loop {
        let st = get_value(c, s, "status").await;
        if st["mode"] == mode {
            return st;
        }
        assert!(t0.elapsed() < within, "mode {mode} not reached: {st}");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
}

/// Waits until run `run`'s record is closed (its outcome no longer `running`: the record
/// closes a moment after the machine goes idle), at most `within`; the record.
pub async fn wait_for_run_end(
    c: &reqwest::Client,
    s: &Server,
    run: u64,
    within: std::time::Duration,
) -> serde_json::Value {
    let t0 = std::time::Instant::now();
    loop {
        let record = get_value(c, s, &format!("runs/{run}")).await;
        if record["outcome"] != "running" {
            return record;
        }
        assert!(t0.elapsed() < within, "run {run} still running: {record}");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
}

/// The paper's track at 5 mm/s, as `POST /observations` takes it.
pub fn paper_observation() -> serde_json::Value {
    serde_json::json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0,
        "hour_angle_end_deg": 8.0, "feed_speed_mm_s": 5.0})
}

/// The value of metric `name` in a `/metrics` text.
pub fn metric_value(metrics: &str, name: &str) -> f64 {
    metrics
        .lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or_else(|| panic!("no metric {name}"))
}

/// `GET /runs/{run}/telemetry.csv` with the helpers' token, as text.
pub async fn telemetry_csv(s: &Server, run: u64) -> String {
    s.client()
        .get(s.url(&format!("runs/{run}/telemetry.csv")))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// The `t_s` column of a telemetry CSV (its first), in whole milliseconds.
pub fn tick_times_ms(csv: &str) -> Vec<i64> {
    csv.lines()
        .skip(1)
        .map(|l| {
            let t_s: f64 = l.split(',').next().unwrap().parse().unwrap();
            (t_s * 1000.0).round() as i64
        })
        .collect()
}

/// `GET /metrics` with the helpers' token.
pub async fn metrics_text(s: &Server) -> String {
    s.client()
        .get(format!("{}metrics", s.root()))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// Every audit row, newest first (`GET /audit`, pages of 1000).
pub async fn audit_rows(s: &Server) -> Vec<serde_json::Value> {
    let mut rows = Vec::new();
    loop {
        let page = get_value(
            &s.client(),
            s,
            &format!("audit?limit=1000&offset={}", rows.len()),
        )
        .await;
        let entries = page["entries"].as_array().expect("an audit page").clone();
        if entries.is_empty() {
            return rows;
        }
        rows.extend(entries);
    }
}

/// A right ascension at the zenith of the 25° N site at 106.856° E now, deg (mean
/// sidereal time: the apparent place is off by the precession since J2000, a third of
/// a degree, which leaves the source near the zenith).
pub fn ra_at_zenith_now_deg() -> f64 {
    let unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    let days = unix_s / 86_400.0 - 10_957.5;
    (280.460_618_37 + 360.985_647_366_29 * days + 106.856).rem_euclid(360.0)
}

/// The UTC instant `seconds_ahead` from now, in whole seconds, ISO 8601 (`…Z`).
pub fn utc_iso_in(seconds_ahead: u64) -> String {
    let unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs()
        + seconds_ahead;
    let mut text = Vec::new();
    feedtrack_sim::csv::write_utc(unix_s as f64, &mut text);
    String::from_utf8(text).unwrap()
}
