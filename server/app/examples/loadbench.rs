//! Load benchmark of `feedtrack serve`: the 1 kHz loop for a minute without load, then a
//! minute with WebSocket clients and a REST client polling as fast as it can, each beside
//! `cyclictest` for the machine's own floor. `make loadbench` (`tools/loadbench.sh`)
//! builds and runs it; `docs/PERFORMANCE.md` has the figures.
//!
//! Every phase starts a fresh service (its lateness quantiles count from the process
//! start, so a fresh process makes them the phase's), starts the paper's observation,
//! measures for the window, stops the observation, exports the run's CSV and ends the
//! service with SIGTERM. Counters (ticks, missed deadlines, drops) are differences
//! between `/metrics` at the start and at the end of the window; the run's recorded
//! `loop_late_us` column gives the lateness of every tick of the run independently of
//! the loop's histogram.
//!
//! ```sh
//! cargo build --release -p feedtrack --bin feedtrack --example loadbench
//! target/release/examples/loadbench --json out/loadbench/loadbench.json
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use anyhow::{Context, bail, ensure};
use clap::Parser;
use futures_util::StreamExt;
use hdrhistogram::Histogram;
use serde::Deserialize;
use serde_json::{Value, json};

/// The paper's observation: declination 30°, hour angle −8° to +8° at 5 mm/s (911 s).
const OBSERVATION: &str = r#"{"declination_deg":30,"hour_angle_start_deg":-8,"hour_angle_end_deg":8,"feed_speed_mm_s":5,"label":"loadbench"}"#;

/// The loop's period, µs (the default profile's 1 kHz).
const PERIOD_US: f64 = 1000.0;

#[derive(Parser, Debug)]
#[command(about = "Load benchmark of feedtrack serve, beside cyclictest")]
struct Args {
    /// The `feedtrack` binary (default: the one built next to this example).
    #[arg(long)]
    bin: Option<PathBuf>,
    /// Length of each phase's measuring window, s.
    #[arg(long, default_value_t = 60)]
    seconds: u64,
    /// WebSocket stream clients in the load phase.
    #[arg(long, default_value_t = 50)]
    clients: usize,
    /// The cyclictest binary.
    #[arg(long, default_value = "cyclictest")]
    cyclictest: PathBuf,
    /// The CPU cyclictest runs on (the loop pins itself to the last CPU, so the default
    /// keeps the two from competing for one CPU at the same SCHED_FIFO priority).
    #[arg(long, default_value_t = 0)]
    cyclictest_cpu: usize,
    /// SCHED_FIFO priority of cyclictest's thread (the loop's is 80).
    #[arg(long, default_value_t = 80)]
    cyclictest_priority: u8,
    /// Where the JSON results go.
    #[arg(long, default_value = "out/loadbench/loadbench.json")]
    json: PathBuf,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let bin = match &args.bin {
        Some(b) => b.clone(),
        None => std::env::current_exe()?
            .parent()
            .and_then(Path::parent)
            .context("no directory above the example")?
            .join("feedtrack"),
    };
    ensure!(
        bin.is_file(),
        "no feedtrack binary at {} (build it with `cargo build --release -p feedtrack`)",
        bin.display()
    );
    let cyclictest_version = Command::new(&args.cyclictest)
        .arg("--help")
        .output()
        .with_context(|| {
            format!(
                "cannot run {} (Debian package rt-tests; tools/loadbench.sh installs it)",
                args.cyclictest.display()
            )
        })?;
    let version = String::from_utf8_lossy(&cyclictest_version.stdout)
        .lines()
        .chain(String::from_utf8_lossy(&cyclictest_version.stderr).lines())
        .find(|l| l.starts_with("cyclictest V"))
        .unwrap_or("cyclictest")
        .trim()
        .to_string();

    let runtime = tokio::runtime::Runtime::new()?;
    let started = now_utc();
    let machine = machine();
    let mut phases = Vec::new();
    for (name, load, faults) in [
        ("no load", false, false),
        ("load", true, false),
        ("load + faults", true, true),
    ] {
        eprintln!(
            "loadbench: phase \"{name}\": {} s{}",
            args.seconds,
            if load {
                format!(
                    " with {} WebSocket clients and one REST client{}",
                    args.clients,
                    if faults {
                        ", a gust or a tracker noise burst injected every 5 s"
                    } else {
                        ""
                    }
                )
            } else {
                String::new()
            }
        );
        let phase = runtime.block_on(run_phase(&args, &bin, name, load, faults))?;
        phases.push(phase);
    }
    let report = json!({
        "started_utc": started,
        "command": std::env::args().collect::<Vec<_>>().join(" "),
        "machine": machine,
        "cyclictest": version,
        "window_s": args.seconds,
        "clients": args.clients,
        "budget": {
            "loop_late_p99_us_below": 100.0,
            "telemetry_dropped": 0,
            "missed_deadlines_at_most": "cyclictest's in the same minute",
        },
        "phases": phases,
    });
    println!("{}", markdown(&report));
    if let Some(dir) = args.json.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.json, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("writing {}", args.json.display()))?;
    eprintln!("loadbench: JSON in {}", args.json.display());
    Ok(())
}

/// One phase: a fresh service, the observation for `args.seconds`, with or without load.
async fn run_phase(
    args: &Args,
    bin: &Path,
    name: &str,
    load: bool,
    faults: bool,
) -> anyhow::Result<Value> {
    let dir = tempfile::tempdir()?;
    let db = dir.path().join("loadbench.db");
    let mut server = Server::start(bin, &db, &dir.path().join("server.log"))?;
    // Signed in as the first start's admin, holding the command lease.
    let mut headers = reqwest::header::HeaderMap::new();
    headers.insert(
        reqwest::header::AUTHORIZATION,
        format!("Bearer {}", server.token).parse()?,
    );
    let http = reqwest::Client::builder()
        .default_headers(headers)
        .build()?;
    let r = http.post(server.url("lease")).send().await?;
    ensure!(r.status().is_success(), "taking the lease: {}", r.status());
    let root = server.base.trim_end_matches("api/v1/").to_string();
    wait_idle(&http, &server).await?;

    // The load's clients connect before the window opens.
    let window: Arc<OnceLock<(Instant, Instant)>> = Arc::new(OnceLock::new());
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut ws_tasks = Vec::new();
    if load {
        let ws_url = format!(
            "{}?access_token={}",
            server.base.replace("http://", "ws://") + "stream",
            server.token
        );
        for _ in 0..args.clients {
            let (ws, _) = tokio_tungstenite::connect_async(&ws_url)
                .await
                .context("a WebSocket client connects")?;
            ws_tasks.push(tokio::spawn(ws_client(ws, window.clone(), stop_rx.clone())));
        }
        let t = Instant::now();
        while metric(&metrics(&http, &root).await?, "feedtrack_stream_clients")
            < args.clients as f64
        {
            ensure!(
                t.elapsed() < Duration::from_secs(10),
                "the service did not see every stream client"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    let before = metrics(&http, &root).await?;
    let uptime_at_start_s = server.spawned.elapsed().as_secs_f64();
    let r = http
        .post(server.url("observations"))
        .header("content-type", "application/json")
        .body(OBSERVATION)
        .send()
        .await?;
    ensure!(
        r.status().as_u16() == 201,
        "starting the observation: {} {}",
        r.status(),
        r.text().await?
    );
    let run_id = r.json::<Value>().await?["run_id"]
        .as_u64()
        .context("no run_id")?;

    // The window: cyclictest and the load run for the same `seconds`.
    let ct_json = dir.path().join("cyclictest.json");
    let cyclictest = Command::new(&args.cyclictest)
        .args([
            "-m",
            "-q",
            "-t",
            "1",
            "-i",
            "1000",
            "-h",
            "100000",
            "-p",
            &args.cyclictest_priority.to_string(),
            "-a",
            &args.cyclictest_cpu.to_string(),
            "-D",
            &format!("{}s", args.seconds),
        ])
        .arg(format!("--json={}", ct_json.display()))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {}", args.cyclictest.display()))?;
    let t0 = Instant::now();
    let t1 = t0 + Duration::from_secs(args.seconds);
    let _ = window.set((t0, t1));
    let at_start = metrics(&http, &root).await?;
    let cpu_at_start = cpu_ticks(server.child.id())?;
    let loadavg_at_start = loadavg();
    let injector =
        faults.then(|| tokio::spawn(inject_faults(http.clone(), server.url("faults"), t1)));
    let rest = if load {
        Some(tokio::spawn(rest_client(
            http.clone(),
            server.url("status"),
            t1,
        )))
    } else {
        None
    };
    tokio::time::sleep_until(t1.into()).await;
    let at_end = metrics(&http, &root).await?;
    let cpu_at_end = cpu_ticks(server.child.id())?;
    let loadavg_at_end = loadavg();
    let memory_loaded = memory(server.child.id())?;
    let status_at_end: Value = http.get(server.url("status")).send().await?.json().await?;
    let _ = stop_tx.send(true);
    let mut clients = Vec::new();
    for t in ws_tasks {
        clients.push(t.await??);
    }
    let rest = match rest {
        Some(t) => Some(t.await??),
        None => None,
    };
    let injected = match injector {
        Some(t) => Some(t.await??),
        None => None,
    };
    ensure!(
        status_at_end["mode"] == "tracking",
        "the observation was not tracking at the window's end: {status_at_end}"
    );
    let ct_status = tokio::task::spawn_blocking(move || cyclictest.wait_with_output()).await??;
    ensure!(
        ct_status.status.success(),
        "cyclictest failed ({}): {}",
        ct_status.status,
        String::from_utf8_lossy(&ct_status.stderr)
    );
    let cyclictest = cyclictest_figures(&ct_json)?;

    // Stop, wait for the run to close, then read what it stored.
    let r = http.post(server.url("observations/stop")).send().await?;
    ensure!(
        r.status().is_success(),
        "stopping: {} {}",
        r.status(),
        r.text().await?
    );
    let run = wait_run_closed(&http, &server, run_id).await?;
    let after = metrics(&http, &root).await?;
    let csv = export_csv(&http, &server, run_id).await?;
    let memory_final = memory(server.child.id())?;
    let log = server.terminate()?;
    let files: u64 = ["", "-wal", "-shm"]
        .iter()
        .filter_map(|s| std::fs::metadata(format!("{}{s}", db.display())).ok())
        .map(|m| m.len())
        .sum();
    let db_bytes = std::fs::metadata(&db)?.len();

    let d = |m: &BTreeMap<String, f64>, n: &str| metric(m, n);
    let window_s = (t1 - t0).as_secs_f64();
    let run_ticks = run["ticks"].as_f64().unwrap_or(f64::NAN);
    let telemetry_bytes = run["telemetry_bytes"].as_f64().unwrap_or(f64::NAN);
    let lateness_q = |q: &str| {
        d(
            &at_end,
            &format!("feedtrack_loop_lateness_seconds{{quantile=\"{q}\"}}"),
        ) * 1e6
    };
    let per_client: Vec<f64> = clients.iter().map(|c| c.status as f64 / window_s).collect();
    let scheduling = log
        .lines()
        .find_map(|l| {
            l.split_once("real-time loop thread: ")
                .map(|(_, s)| s.trim().to_string())
        })
        .unwrap_or_else(|| "not logged".into());
    let cpu_s = (cpu_at_end - cpu_at_start) as f64 / 100.0;
    eprintln!("loadbench: phase \"{name}\" done");
    Ok(json!({
        "phase": name,
        "load": load,
        "loop_scheduling": scheduling,
        "service_uptime_at_window_start_s": uptime_at_start_s,
        "loadavg_at_window_start": loadavg_at_start,
        "loadavg_at_window_end": loadavg_at_end,
        "window_s": window_s,
        "loop": {
            "ticks_in_window": d(&at_end, "feedtrack_loop_ticks_total") - d(&at_start, "feedtrack_loop_ticks_total"),
            "missed_deadlines_in_window": d(&at_end, "feedtrack_loop_missed_deadlines_total") - d(&at_start, "feedtrack_loop_missed_deadlines_total"),
            "missed_deadlines_during_run": d(&after, "feedtrack_loop_missed_deadlines_total") - d(&before, "feedtrack_loop_missed_deadlines_total"),
            "telemetry_dropped_during_run": d(&after, "feedtrack_telemetry_dropped_total") - d(&before, "feedtrack_telemetry_dropped_total"),
            "events_dropped_during_run": d(&after, "feedtrack_events_dropped_total") - d(&before, "feedtrack_events_dropped_total"),
            "recorder_samples_dropped_during_run": d(&after, "feedtrack_recorder_samples_dropped_total") - d(&before, "feedtrack_recorder_samples_dropped_total"),
            "recorder_chunks_failed_during_run": d(&after, "feedtrack_recorder_chunks_failed_total") - d(&before, "feedtrack_recorder_chunks_failed_total"),
            "max_tick_compute_us": d(&at_end, "feedtrack_loop_max_tick_seconds") * 1e6,
            "histogram_since_process_start": {
                "ticks": d(&at_end, "feedtrack_loop_lateness_seconds_count"),
                "late_p50_us": lateness_q("0.5"),
                "late_p99_us": lateness_q("0.99"),
                "late_p999_us": lateness_q("0.999"),
                "late_max_us": lateness_q("1"),
            },
            "recorded_run": csv.lateness,
        },
        "cyclictest": cyclictest,
        "recorder": {
            "run_id": run_id,
            "outcome": run["outcome"],
            "ticks_stored": run_ticks,
            "csv_rows": csv.rows,
            "telemetry_bytes": telemetry_bytes,
            "telemetry_bytes_per_tick": telemetry_bytes / run_ticks,
            "database_bytes": db_bytes,
            "database_files_bytes": files,
            "database_bytes_per_tick": db_bytes as f64 / run_ticks,
            "csv_export_s": csv.seconds,
            "csv_export_bytes": csv.bytes,
            "csv_export_rows_per_s": csv.rows as f64 / csv.seconds,
        },
        "server": {
            "vm_rss_kib_window_end": memory_loaded.0,
            "vm_hwm_kib_window_end": memory_loaded.1,
            "vm_rss_kib_after_export": memory_final.0,
            "vm_hwm_kib_after_export": memory_final.1,
            "cpu_s_in_window": cpu_s,
            "cpu_percent_of_one_core": 100.0 * cpu_s / window_s,
        },
        "websocket": if load { json!({
            "clients": clients.len(),
            "status_per_s_min": per_client.iter().copied().fold(f64::INFINITY, f64::min),
            "status_per_s_mean": per_client.iter().sum::<f64>() / per_client.len().max(1) as f64,
            "status_per_s_max": per_client.iter().copied().fold(0.0, f64::max),
            "messages_total": clients.iter().map(|c| c.messages).sum::<u64>(),
            "longest_gap_ms": clients.iter().map(|c| c.longest_gap_ms).fold(0.0, f64::max),
            "events_per_client_min": clients.iter().map(|c| c.events).min().unwrap_or(0),
            "events_per_client_max": clients.iter().map(|c| c.events).max().unwrap_or(0),
            "event_seq_gaps": clients.iter().map(|c| c.seq_gaps).sum::<u64>(),
            "alarm_events_per_client_min": clients.iter().map(|c| c.alarm_events).min().unwrap_or(0),
            "events_sent_in_window": d(&at_end, "feedtrack_stream_events_total") - d(&at_start, "feedtrack_stream_events_total"),
            "clients_cut_off_for_overflow": d(&after, "feedtrack_stream_clients_overflowed_total") - d(&before, "feedtrack_stream_clients_overflowed_total"),
        }) } else { Value::Null },
        "faults": injected.map(|n| json!({"injected": n, "every_s": 5.0})).unwrap_or(Value::Null),
        "rest": rest.map(|r| json!({
            "requests": r.requests,
            "errors": r.errors,
            "requests_per_s": r.requests as f64 / window_s,
            "latency_p50_us": r.latency.value_at_quantile(0.5),
            "latency_p99_us": r.latency.value_at_quantile(0.99),
            "latency_max_us": r.latency.max(),
        })).unwrap_or(Value::Null),
    }))
}

/// The service under test; killed when dropped.
struct Server {
    child: Child,
    base: String,
    /// The admin token of the first start's sign-in URL.
    token: String,
    spawned: Instant,
    log: PathBuf,
}

impl Server {
    fn start(bin: &Path, db: &Path, log: &Path) -> anyhow::Result<Server> {
        let spawned = Instant::now();
        let mut command = Command::new(bin);
        command
            .args([
                "serve",
                "--listen",
                "127.0.0.1:0",
                "--sim-park",
                "paper-start",
            ])
            .arg("--db")
            .arg(db)
            .stderr(std::fs::File::create(log)?);
        let with_log = |e: String| {
            anyhow::anyhow!(
                "{e}; its log: {}",
                std::fs::read_to_string(log).unwrap_or_default()
            )
        };
        let mut started = feedtrack_testkit::console::start(command).map_err(with_log)?;
        // A fresh database: the notice is the first admin's sign-in URL.
        let token = started
            .sign_in()
            .map_err(with_log)?
            .with_context(|| format!("no sign-in URL printed: {:?}", started.notice))?;
        let base = started.api_base();
        let child = started.child;
        Ok(Server {
            child,
            base,
            token,
            spawned,
            log: log.to_path_buf(),
        })
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// SIGTERM, a clean exit, and the service's log.
    fn terminate(&mut self) -> anyhow::Result<String> {
        let pid = self.child.id().to_string();
        ensure!(
            Command::new("kill")
                .args(["-TERM", &pid])
                .status()?
                .success(),
            "kill -TERM {pid}"
        );
        let status = self.child.wait()?;
        let log = std::fs::read_to_string(&self.log).unwrap_or_default();
        ensure!(
            status.success(),
            "the service ended with {status}; its log:\n{log}"
        );
        Ok(log)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

async fn wait_idle(http: &reqwest::Client, server: &Server) -> anyhow::Result<()> {
    let t = Instant::now();
    loop {
        if let Ok(r) = http.get(server.url("status")).send().await
            && let Ok(s) = r.json::<Value>().await
            && s["mode"] == "idle"
        {
            return Ok(());
        }
        ensure!(
            t.elapsed() < Duration::from_secs(20),
            "the service did not become idle"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn wait_run_closed(
    http: &reqwest::Client,
    server: &Server,
    run_id: u64,
) -> anyhow::Result<Value> {
    let t = Instant::now();
    loop {
        let run: Value = http
            .get(server.url(&format!("runs/{run_id}")))
            .send()
            .await?
            .json()
            .await?;
        if run["outcome"] != "running" && run["ended_at_ms"].is_number() {
            return Ok(run);
        }
        ensure!(
            t.elapsed() < Duration::from_secs(60),
            "run {run_id} was not closed 60 s after the stop: {run}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// `GET /metrics`, each sample by its name with labels.
async fn metrics(http: &reqwest::Client, root: &str) -> anyhow::Result<BTreeMap<String, f64>> {
    let text = http
        .get(format!("{root}metrics"))
        .send()
        .await?
        .error_for_status()?
        .text()
        .await?;
    Ok(text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.rsplit_once(' '))
        .filter_map(|(k, v)| Some((k.to_string(), v.parse().ok()?)))
        .collect())
}

fn metric(m: &BTreeMap<String, f64>, name: &str) -> f64 {
    m.get(name).copied().unwrap_or(f64::NAN)
}

/// What one WebSocket client received in the window.
struct WsCount {
    status: u64,
    messages: u64,
    longest_gap_ms: f64,
    /// Events received in the window, alarm changes among them.
    events: u64,
    alarm_events: u64,
    /// Events missing between two received ones (by their `seq`), the whole connection.
    seq_gaps: u64,
}

#[derive(Deserialize)]
struct Typed {
    #[serde(rename = "type")]
    kind: String,
    seq: Option<u64>,
    next_seq: Option<u64>,
    event: Option<Value>,
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn ws_client(
    mut ws: Ws,
    window: Arc<OnceLock<(Instant, Instant)>>,
    mut stop: tokio::sync::watch::Receiver<bool>,
) -> anyhow::Result<WsCount> {
    use tokio_tungstenite::tungstenite::Message;
    let mut count = WsCount {
        status: 0,
        messages: 0,
        longest_gap_ms: 0.0,
        events: 0,
        alarm_events: 0,
        seq_gaps: 0,
    };
    let mut last: Option<Instant> = None;
    let mut next_seq: Option<u64> = None;
    loop {
        let m = tokio::select! {
            m = ws.next() => m,
            _ = stop.changed() => break,
        };
        let Some(m) = m else {
            bail!("the stream closed during the window");
        };
        let now = Instant::now();
        let Message::Text(text) = m? else { continue };
        let typed = serde_json::from_str::<Typed>(text.as_str())?;
        // Every event's number, the whole connection long: none may be missing.
        match (typed.kind.as_str(), typed.next_seq, typed.seq) {
            ("hello", Some(n), _) => next_seq = Some(n),
            ("event", _, Some(seq)) => {
                if let Some(want) = next_seq {
                    count.seq_gaps += seq.saturating_sub(want);
                }
                next_seq = Some(seq + 1);
            }
            _ => {}
        }
        let Some(&(t0, t1)) = window.get() else {
            continue;
        };
        if now < t0 || now >= t1 {
            continue;
        }
        {
            count.messages += 1;
            if typed.kind == "event" {
                count.events += 1;
                if typed.event.as_ref().is_some_and(|e| e["kind"] == "alarm") {
                    count.alarm_events += 1;
                }
            }
            if typed.kind == "status" {
                count.status += 1;
                let since = last.unwrap_or(t0);
                count.longest_gap_ms = count.longest_gap_ms.max((now - since).as_secs_f64() * 1e3);
                last = Some(now);
            }
        }
    }
    let _ = ws.close(None).await;
    Ok(count)
}

/// Every 5 s until `until`, a 2 s fault the observation rides through: a 300 N gust on
/// the cabin (northwards) and a 0.5 mm tracker noise burst, in turn. Returns how many were injected.
async fn inject_faults(http: reqwest::Client, url: String, until: Instant) -> anyhow::Result<u64> {
    let faults = [
        json!({"kind": "gust", "duration_s": 2.0, "force_n": [300.0, 0.0, 0.0], "rise_s": 0.5}),
        json!({"kind": "tracker_noise", "duration_s": 2.0, "sigma_mm": 0.5, "sigma_mrad": 0.05}),
    ];
    let mut injected = 0u64;
    let mut next = Instant::now() + Duration::from_secs(1);
    while next + Duration::from_secs(2) < until {
        tokio::time::sleep_until(next.into()).await;
        let fault = &faults[injected as usize % faults.len()];
        let r = http.post(&url).json(fault).send().await?;
        ensure!(
            r.status().as_u16() == 201,
            "injecting {fault}: {} {}",
            r.status(),
            r.text().await?
        );
        injected += 1;
        next += Duration::from_secs(5);
    }
    Ok(injected)
}

/// What the REST client did in the window.
struct RestCount {
    requests: u64,
    errors: u64,
    latency: Histogram<u64>,
}

/// `GET /status` back to back until `until`; latency in µs.
async fn rest_client(
    http: reqwest::Client,
    url: String,
    until: Instant,
) -> anyhow::Result<RestCount> {
    let mut count = RestCount {
        requests: 0,
        errors: 0,
        latency: Histogram::new_with_bounds(1, 60_000_000, 3)?,
    };
    while Instant::now() < until {
        let t = Instant::now();
        let ok = match http.get(&url).send().await {
            Ok(r) => r.status().is_success() && r.bytes().await.is_ok(),
            Err(_) => false,
        };
        count
            .latency
            .saturating_record(t.elapsed().as_micros() as u64);
        count.requests += 1;
        if !ok {
            count.errors += 1;
        }
    }
    Ok(count)
}

/// The run's CSV export, timed, and the lateness of every recorded tick.
struct Csv {
    rows: u64,
    bytes: u64,
    seconds: f64,
    lateness: Value,
}

async fn export_csv(http: &reqwest::Client, server: &Server, run_id: u64) -> anyhow::Result<Csv> {
    let t = Instant::now();
    let mut r = http
        .get(server.url(&format!("runs/{run_id}/telemetry.csv")))
        .send()
        .await?
        .error_for_status()?;
    let mut body = Vec::new();
    while let Some(chunk) = r.chunk().await? {
        body.extend_from_slice(&chunk);
    }
    let seconds = t.elapsed().as_secs_f64();
    let text = std::str::from_utf8(&body)?;
    let mut lines = text.lines();
    let header = lines.next().context("an empty CSV")?;
    let column = header
        .split(',')
        .position(|c| c == "loop_late_us")
        .context("no loop_late_us column")?;
    let mut late: Vec<f64> = Vec::new();
    for line in lines {
        let v = line
            .split(',')
            .nth(column)
            .context("a short CSV row")?
            .parse::<f64>()
            .context("loop_late_us")?;
        late.push(v);
    }
    let rows = late.len() as u64;
    // Missed deadlines as the loop counts them (every tick more than one period late)
    // and the late wake-ups that cause them (the first of each such run of ticks).
    let missed = late.iter().filter(|&&v| v > PERIOD_US).count();
    let wakeups = late
        .iter()
        .enumerate()
        .filter(|&(i, &v)| v > PERIOD_US && (i == 0 || late[i - 1] <= PERIOD_US))
        .count();
    late.sort_by(f64::total_cmp);
    let q = |p: f64| -> f64 {
        if late.is_empty() {
            return f64::NAN;
        }
        let rank = ((p * late.len() as f64).ceil() as usize).clamp(1, late.len());
        late[rank - 1]
    };
    let lateness = json!({
        "ticks": rows,
        "late_p50_us": q(0.5),
        "late_p99_us": q(0.99),
        "late_p999_us": q(0.999),
        "late_max_us": late.last().copied().unwrap_or(f64::NAN),
        "missed_deadlines": missed,
        "late_wakeups_over_one_period": wakeups,
    });
    Ok(Csv {
        rows,
        bytes: body.len() as u64,
        seconds,
        lateness,
    })
}

/// cyclictest's JSON: its samples, their quantiles, and the samples later than one period.
fn cyclictest_figures(path: &Path) -> anyhow::Result<Value> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let t = &v["thread"]["0"];
    let cycles = t["cycles"].as_u64().context("cyclictest: no cycles")?;
    let mut hist: Vec<(u64, u64)> = t["histogram"]
        .as_object()
        .context("cyclictest: no histogram")?
        .iter()
        .filter_map(|(k, n)| Some((k.parse().ok()?, n.as_u64()?)))
        .collect();
    hist.sort_unstable();
    let in_histogram: u64 = hist.iter().map(|h| h.1).sum();
    // Samples of 100 ms or more fall out of the histogram; count them as the maximum.
    let overflows = cycles.saturating_sub(in_histogram);
    let max = t["max"].as_u64().unwrap_or(0);
    let quantile = |p: f64| -> u64 {
        let rank = ((p * cycles as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for &(us, n) in &hist {
            seen += n;
            if seen >= rank {
                return us;
            }
        }
        max
    };
    let period = PERIOD_US as u64;
    let over: u64 = hist
        .iter()
        .filter(|h| h.0 >= period)
        .map(|h| h.1)
        .sum::<u64>()
        + overflows;
    // A loop that runs its missed ticks back to back counts a wake-up L µs late as
    // about L / period missed deadlines; cyclictest skips the periods it slept through.
    let period_equivalent: u64 = hist
        .iter()
        .filter(|h| h.0 >= period)
        .map(|&(us, n)| us / period * n)
        .sum::<u64>()
        + overflows * (max / period);
    Ok(json!({
        "samples": cycles,
        "min_us": t["min"],
        "avg_us": t["avg"],
        "p50_us": quantile(0.5),
        "p99_us": quantile(0.99),
        "p999_us": quantile(0.999),
        "max_us": max,
        "samples_over_one_period": over,
        "periods_slept_through": period_equivalent,
        "histogram_overflows": overflows,
        "cpu": t["cpu"],
    }))
}

/// utime + stime of a process, clock ticks (USER_HZ, 100 on Linux).
fn cpu_ticks(pid: u32) -> anyhow::Result<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))?;
    let after = stat.rsplit_once(')').context("/proc stat")?.1;
    let f: Vec<&str> = after.split_whitespace().collect();
    // Fields 14 and 15 of stat(5); `after` starts at field 3.
    Ok(f[11].parse::<u64>()? + f[12].parse::<u64>()?)
}

/// (VmRSS, VmHWM) of a process, KiB.
fn memory(pid: u32) -> anyhow::Result<(u64, u64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let field = |name: &str| -> anyhow::Result<u64> {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .context("no such field")?
            .parse()
            .with_context(|| format!("/proc/{pid}/status {name}"))
    };
    Ok((field("VmRSS:")?, field("VmHWM:")?))
}

fn machine() -> Value {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name"))
        .map(|l| l.trim_start_matches([' ', '\t', ':']).to_string());
    let uname = Command::new("uname")
        .arg("-srm")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    json!({
        "cpus": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0),
        "cpu_model": model,
        "kernel": uname,
    })
}

/// The first three fields of /proc/loadavg: what else the machine ran.
fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ")
}

fn now_utc() -> String {
    Command::new("date")
        .args(["-u", "+%Y-%m-%dT%H:%M:%SZ"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}

/// The report as a markdown table, one column per phase.
fn markdown(report: &Value) -> String {
    let phases = report["phases"].as_array().cloned().unwrap_or_default();
    let mut rows: Vec<(String, Vec<String>, String)> = Vec::new();
    let mut row = |what: &str, f: &dyn Fn(&Value) -> String, budget: &str| {
        rows.push((
            what.to_string(),
            phases.iter().map(f).collect(),
            budget.to_string(),
        ));
    };
    let n = |v: &Value, digits: usize| match v.as_f64() {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "—".into(),
    };
    let quantiles = |h: &Value| {
        format!(
            "{} / **{}** / {} / {}",
            n(&h["late_p50_us"], 1),
            n(&h["late_p99_us"], 1),
            n(&h["late_p999_us"], 0),
            n(&h["late_max_us"], 0)
        )
    };
    row(
        "loop lateness p50 / p99 / p99.9 / max, µs (loop's histogram, since the service started)",
        &|p| quantiles(&p["loop"]["histogram_since_process_start"]),
        "p99 < 100",
    );
    row(
        "loop lateness p50 / p99 / p99.9 / max, µs (every tick of the recorded run)",
        &|p| quantiles(&p["loop"]["recorded_run"]),
        "p99 < 100",
    );
    row(
        "loop missed deadlines in the window (ticks > 1 ms late, /metrics difference)",
        &|p| {
            format!(
                "**{}** of {}",
                n(&p["loop"]["missed_deadlines_in_window"], 0),
                n(&p["loop"]["ticks_in_window"], 0)
            )
        },
        "≤ cyclictest",
    );
    row(
        "loop late wake-ups > 1 ms in the run (first tick of each late run of ticks)",
        &|p| {
            n(
                &p["loop"]["recorded_run"]["late_wakeups_over_one_period"],
                0,
            )
        },
        "",
    );
    row(
        "cyclictest samples > 1 ms (its missed deadlines)",
        &|p| {
            format!(
                "**{}** of {}",
                n(&p["cyclictest"]["samples_over_one_period"], 0),
                n(&p["cyclictest"]["samples"], 0)
            )
        },
        "",
    );
    row(
        "cyclictest periods slept through (Σ ⌊latency / 1 ms⌋, as the loop would count them)",
        &|p| n(&p["cyclictest"]["periods_slept_through"], 0),
        "",
    );
    row(
        "cyclictest p50 / p99 / p99.9 / max, µs",
        &|p| {
            let c = &p["cyclictest"];
            format!(
                "{} / {} / {} / {}",
                n(&c["p50_us"], 0),
                n(&c["p99_us"], 0),
                n(&c["p999_us"], 0),
                n(&c["max_us"], 0)
            )
        },
        "",
    );
    row(
        "telemetry dropped by the loop / by the recorder, during the run",
        &|p| {
            format!(
                "**{}** / {}",
                n(&p["loop"]["telemetry_dropped_during_run"], 0),
                n(&p["loop"]["recorder_samples_dropped_during_run"], 0)
            )
        },
        "0",
    );
    row(
        "ticks stored / CSV rows exported",
        &|p| {
            format!(
                "{} / {}",
                n(&p["recorder"]["ticks_stored"], 0),
                n(&p["recorder"]["csv_rows"], 0)
            )
        },
        "equal",
    );
    row(
        "stored bytes per tick: recorder's chunks / database file",
        &|p| {
            format!(
                "{} / {}",
                n(&p["recorder"]["telemetry_bytes_per_tick"], 1),
                n(&p["recorder"]["database_bytes_per_tick"], 1)
            )
        },
        "≤ 200",
    );
    row(
        "CSV export over HTTP, rows/s",
        &|p| n(&p["recorder"]["csv_export_rows_per_s"], 0),
        "≥ 200 000",
    );
    row(
        "WebSocket status messages per client per s, min / mean",
        &|p| {
            let w = &p["websocket"];
            if w.is_null() {
                "—".into()
            } else {
                format!(
                    "{} / {} ({} clients, longest gap {} ms)",
                    n(&w["status_per_s_min"], 1),
                    n(&w["status_per_s_mean"], 1),
                    w["clients"],
                    n(&w["longest_gap_ms"], 0)
                )
            }
        },
        "30",
    );
    row(
        "stream events per client in the window (min / max; alarm changes), event numbers missing, clients cut off",
        &|p| {
            let w = &p["websocket"];
            if w.is_null() {
                "—".into()
            } else {
                format!(
                    "{} / {} ({}); **{}** missing; {} cut off",
                    w["events_per_client_min"],
                    w["events_per_client_max"],
                    w["alarm_events_per_client_min"],
                    w["event_seq_gaps"],
                    w["clients_cut_off_for_overflow"]
                )
            }
        },
        "0 missing",
    );
    row(
        "faults injected in the window (gust, tracker noise, in turn)",
        &|p| {
            let f = &p["faults"];
            if f.is_null() {
                "—".into()
            } else {
                format!("{} every 5 s", f["injected"])
            }
        },
        "",
    );
    row(
        "REST GET /status: requests/s, latency p50 / p99 / max, µs",
        &|p| {
            let r = &p["rest"];
            if r.is_null() {
                "—".into()
            } else {
                format!(
                    "{} req/s; {} / {} / {}{}",
                    n(&r["requests_per_s"], 0),
                    r["latency_p50_us"],
                    r["latency_p99_us"],
                    r["latency_max_us"],
                    if r["errors"].as_u64().unwrap_or(0) > 0 {
                        format!(" ({} errors)", r["errors"])
                    } else {
                        String::new()
                    }
                )
            }
        },
        "",
    );
    row(
        "service VmRSS at the window's end / VmHWM after the export, MiB",
        &|p| {
            let s = &p["server"];
            let mib = |v: &Value| n(&json!(v.as_f64().unwrap_or(f64::NAN) / 1024.0), 1);
            format!(
                "{} / {}",
                mib(&s["vm_rss_kib_window_end"]),
                mib(&s["vm_hwm_kib_after_export"])
            )
        },
        "",
    );
    row(
        "service CPU in the window, % of one core",
        &|p| n(&p["server"]["cpu_percent_of_one_core"], 0),
        "",
    );
    let mut out = String::new();
    out.push_str(&format!(
        "feedtrack load benchmark, {} ({} CPUs, {}, {}); {} s per phase; {}\n\n",
        report["started_utc"].as_str().unwrap_or(""),
        report["machine"]["cpus"],
        report["machine"]["cpu_model"].as_str().unwrap_or("?"),
        report["machine"]["kernel"].as_str().unwrap_or("?"),
        report["window_s"],
        report["cyclictest"].as_str().unwrap_or("")
    ));
    out.push_str("| what |");
    for p in &phases {
        out.push_str(&format!(" {} |", p["phase"].as_str().unwrap_or("?")));
    }
    out.push_str(" budget |\n|---|");
    for _ in &phases {
        out.push_str("---|");
    }
    out.push_str("---|\n");
    for (what, cells, budget) in rows {
        out.push_str(&format!("| {what} |"));
        for c in cells {
            out.push_str(&format!(" {c} |"));
        }
        out.push_str(&format!(" {budget} |\n"));
    }
    for p in &phases {
        out.push_str(&format!(
            "\n{}: loop thread {}; run {} {}; load average {} at the window's start, {} at its end",
            p["phase"].as_str().unwrap_or("?"),
            p["loop_scheduling"].as_str().unwrap_or("?"),
            p["recorder"]["run_id"],
            p["recorder"]["outcome"].as_str().unwrap_or("?"),
            p["loadavg_at_window_start"].as_str().unwrap_or("?"),
            p["loadavg_at_window_end"].as_str().unwrap_or("?"),
        ));
    }
    out.push('\n');
    out
}
