//! `feedtrack serve` as the real binary on a free loopback port: it prints its address,
//! answers health, profile and OpenAPI requests, refuses unknown paths with a JSON 404,
//! and stops cleanly on SIGTERM.

use crate::common::Server;
use std::process::Command;

async fn get_json(client: &reqwest::Client, url: &str) -> serde_json::Value {
    let response = client.get(url).send().await.unwrap();
    assert!(
        response.status().is_success(),
        "{url}: {}",
        response.status()
    );
    response.json().await.unwrap()
}

#[tokio::test]
async fn health_profile_and_openapi_answer_and_unknown_paths_are_json_404s() {
    let server = Server::start(&[]);
    assert!(server.base.ends_with("/api/v1/"), "{}", server.base);
    let client = server.client();
    let health = get_json(&client, &server.url("health")).await;
    assert_eq!(health["status"], "ok");
    assert_eq!(health["profile"], "sim-50m");
    assert_eq!(health["simulated"], true);

    let profile = get_json(&client, &server.url("profile")).await;
    assert_eq!(profile["stewart"]["stroke_m"], 0.254);
    assert_eq!(profile["drivers"]["tracker"]["kind"], "sim");

    let doc = get_json(&client, &server.url("openapi.json")).await;
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
    assert!(doc["paths"]["/health"]["get"].is_object(), "{doc}");
    assert!(doc["paths"]["/profile"]["get"].is_object());
    assert_eq!(doc["servers"][0]["url"], "/api/v1");

    // The dashboard's page, or one that says how to build it: HTML either way.
    let root = client.get(server.root()).send().await.unwrap();
    assert!(
        root.status() == 200 || root.status() == 404,
        "{}",
        root.status()
    );
    assert!(root.text().await.unwrap().contains("feedtrack"));

    let missing = client
        .get(server.url("no/such/thing"))
        .send()
        .await
        .unwrap();
    assert_eq!(missing.status(), 404);
    let body: serde_json::Value = missing.json().await.unwrap();
    assert!(
        body["error"]
            .as_str()
            .unwrap()
            .contains("/api/v1/no/such/thing")
    );
}

#[test]
fn sigterm_stops_the_service_cleanly() {
    Server::start(&[]).terminate();
}

#[test]
fn an_invalid_profile_is_refused_before_listening() {
    let dir = std::env::temp_dir().join(format!("feedtrack-test-{}-serve", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = concat!(env!("CARGO_MANIFEST_DIR"), "/../profiles/sim-50m.toml");
    let bad = std::fs::read_to_string(good)
        .unwrap()
        .replace("rate_hz = 1000.0", "rate_hz = -5.0");
    let path = dir.join("bad.toml");
    std::fs::write(&path, bad).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args([
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--profile",
            path.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("control.rate_hz"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test]
async fn metrics_are_in_the_prometheus_text_format() {
    let server = Server::start(&[]);
    let root = server.base.trim_end_matches("api/v1/").to_string();
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    // A scraper signs in like any viewer (Prometheus: `authorization: credentials`).
    let r = server
        .client()
        .get(format!("{root}metrics"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/plain")
    );
    let text = r.text().await.unwrap();
    let value = |name: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.starts_with(name) && !l.starts_with('#'))
            .unwrap_or_else(|| panic!("{name} missing in\n{text}"));
        line.rsplit(' ').next().unwrap().parse().unwrap()
    };
    assert!(value("feedtrack_loop_ticks_total") > 100.0, "the loop runs");
    assert_eq!(value("feedtrack_telemetry_dropped_total"), 0.0);
    assert_eq!(value("feedtrack_mode"), 0.0, "idle");
    assert_eq!(value("feedtrack_runs"), 0.0);
    // The histogram's buckets are cumulative and end at the count of all ticks.
    let buckets: Vec<(f64, f64)> = text
        .lines()
        .filter_map(|l| l.strip_prefix("feedtrack_loop_lateness_histogram_seconds_bucket{le=\""))
        .map(|l| {
            let (le, count) = l.split_once("\"} ").unwrap();
            (le.parse().unwrap(), count.parse().unwrap())
        })
        .collect();
    assert_eq!(buckets.len(), 13, "12 bounds and +Inf");
    assert!(buckets.windows(2).all(|w| w[0].1 <= w[1].1), "{buckets:?}");
    let total = value("feedtrack_loop_lateness_histogram_seconds_count");
    assert_eq!(buckets.last().unwrap().1, total);
    assert!(total > 0.0);
    // The summary's quantiles are ordered, and each one agrees with the histogram of the
    // same ticks (to its 0.1 % precision, and 1 % of the ticks): a bucket bound 1 % above
    // a quantile holds at least its share of the ticks, one 1 % below it at most that
    // share. A quantile in the wrong unit, or from another histogram, fails here.
    let quantiles: Vec<(f64, f64)> = ["0.5", "0.99", "0.999", "1"]
        .iter()
        .map(|q| {
            let v = value(&format!(
                "feedtrack_loop_lateness_seconds{{quantile=\"{q}\"}}"
            ));
            (q.parse().unwrap(), v)
        })
        .collect();
    eprintln!("loop lateness quantiles (q, s): {quantiles:?}; buckets (le, count): {buckets:?}");
    assert!(
        quantiles.windows(2).all(|w| w[0].1 <= w[1].1),
        "{quantiles:?}"
    );
    assert_eq!(value("feedtrack_loop_lateness_seconds_count"), total);
    for &(q, v) in &quantiles[..3] {
        for &(le, count) in &buckets[..12] {
            let share = count / total;
            if le >= v * 1.01 {
                assert!(
                    share >= q - 0.01,
                    "p{q} = {v} s, yet {share} of ticks ≤ {le} s"
                );
            }
            if le <= v * 0.99 {
                assert!(
                    share <= q + 0.01,
                    "p{q} = {v} s, yet {share} of ticks ≤ {le} s"
                );
            }
        }
    }
    // The maximum: no tick beyond it, so every bound above it holds them all.
    let max = quantiles[3].1;
    for &(le, count) in &buckets[..12] {
        if le >= max * 1.01 {
            assert!(
                count == total,
                "max {max} s, yet {count} of {total} ticks ≤ {le} s"
            );
        }
    }
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let v = line.rsplit(' ').next().unwrap();
        assert!(v.parse::<f64>().is_ok(), "not a number: {line}");
    }
}

#[tokio::test]
async fn a_body_over_the_limit_is_a_413_and_changes_nothing() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let client = server.client();
    // A valid observation padded with a 100 kB label.
    let body = serde_json::json!({
        "declination_deg": 30.0, "hour_angle_start_deg": -8.0, "hour_angle_end_deg": 8.0,
        "label": "x".repeat(100_000),
    });
    let r = client
        .post(server.url("observations"))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 413);
    let text = r.text().await.unwrap();
    assert!(text.contains("larger than 65536 bytes"), "{text}");
    let status = get_json(&client, &server.url("status")).await;
    assert_eq!(status["mode"], "idle");
    assert_eq!(status["run_id"], serde_json::Value::Null);
}

#[tokio::test]
async fn a_cross_origin_request_is_refused_and_changes_nothing() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let client = server.client();
    let host = server.base.trim_start_matches("http://");
    let host = host.split('/').next().unwrap().to_string();
    // What a form on a foreign page would send: no body, its own Origin.
    let r = client
        .post(server.url("estop"))
        .header("origin", "http://evil.example")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 403);
    assert!(r.text().await.unwrap().contains("cross-origin"));
    let status = get_json(&client, &server.url("status")).await;
    assert_eq!(status["mode"], "idle", "the E-stop did not happen");
    // The console's own page, and tools that send no Origin, are served.
    let same = client
        .get(server.url("status"))
        .header("origin", format!("http://{host}"))
        .send()
        .await
        .unwrap();
    assert_eq!(same.status(), 200);
    let r = client
        .post(server.url("estop"))
        .header("origin", format!("http://{host}"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let status = get_json(&client, &server.url("status")).await;
    assert_eq!(status["mode"], "estopped");
}

#[tokio::test]
async fn a_request_whose_body_never_arrives_is_a_408_and_changes_nothing_while_the_stream_lives_on()
{
    use futures_util::StreamExt;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    let server = Server::start(&["--sim-park", "paper-start", "--request-timeout-s", "1"]);
    let client = server.client();
    let mut stream = server.connect_stream().await;
    let authority = server.authority();
    let mut tcp = tokio::net::TcpStream::connect(&authority).await.unwrap();
    // The head promises 200 bytes; the start of a valid observation follows, then nothing.
    let token = server.token.clone().expect("signed in");
    let head = format!(
        "POST /api/v1/observations HTTP/1.1\r\nHost: {authority}\r\n\
         Authorization: Bearer {token}\r\n\
         Content-Type: application/json\r\nContent-Length: 200\r\n\r\n\
         {{\"declination_deg\": 30.0, \"hour_angle_start_deg\": -8.0,"
    );
    tcp.write_all(head.as_bytes()).await.unwrap();
    let t0 = std::time::Instant::now();
    let mut answer = vec![0u8; 4096];
    let n = tokio::time::timeout(std::time::Duration::from_secs(5), tcp.read(&mut answer))
        .await
        .expect("an answer before the client gives up")
        .unwrap();
    let answer = String::from_utf8_lossy(&answer[..n]).to_string();
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(answer.contains("within 1.0 s"), "{answer}");
    assert!(t0.elapsed() >= std::time::Duration::from_millis(900));

    let status = get_json(&client, &server.url("status")).await;
    assert_eq!(status["mode"], "idle");
    assert_eq!(status["run_id"], serde_json::Value::Null);
    // The stream, open for longer than the deadline, still delivers.
    let mut snapshots = 0;
    while snapshots < 3 {
        let message = tokio::time::timeout(std::time::Duration::from_secs(2), stream.next())
            .await
            .expect("the stream still sends")
            .unwrap()
            .unwrap();
        if message.is_text() {
            snapshots += 1;
        }
    }
}

#[test]
fn a_request_timeout_outside_its_range_is_refused_before_start() {
    for bad in ["0", "-1", "601", "NaN", "soon"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_feedtrack"))
            .args(["serve", "--listen", "127.0.0.1:0"])
            .arg(format!("--request-timeout-s={bad}"))
            .output()
            .unwrap();
        assert!(!out.status.success(), "{bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--request-timeout-s"), "{bad}: {err}");
    }
}

#[tokio::test]
async fn malformed_ids_and_paging_are_json_400s_and_the_document_says_where_parameters_go() {
    let server = Server::start(&[]);
    let client = server.client();
    for path in [
        "runs/abc",
        "runs/9223372036854775808",
        "runs/abc/telemetry.csv",
        "runs/abc/telemetry.parquet",
        "runs/1.5/series?columns=t_s",
        "runs?limit=501",
        "runs?offset=-1",
    ] {
        let r = client.get(server.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 400, "{path}");
        let body: serde_json::Value = r.json().await.expect("a JSON error body");
        assert!(
            body["error"].as_str().is_some_and(|e| !e.is_empty()),
            "{path}: {body}"
        );
    }
    let doc = get_json(&client, &server.url("openapi.json")).await;
    for (path, name) in [("/runs", "limit"), ("/runs/{id}/series", "columns")] {
        let params = doc["paths"][path]["get"]["parameters"].as_array().unwrap();
        let p = params.iter().find(|p| p["name"] == name).unwrap();
        assert_eq!(p["in"], "query", "{path} {name}");
    }
    // `GET /gains` answers the settings plus `current`; its schema must allow both.
    let gains = &doc["components"]["schemas"]["GainsState"];
    assert!(gains["properties"]["current"].is_object(), "{gains}");
    assert!(gains["properties"]["executive"].is_object(), "{gains}");
}
