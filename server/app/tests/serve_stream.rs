//! The stream's rate follows `--stream-rate-hz`, each snapshot carries the loop's latest
//! telemetry sample under the CSV's column names, and a rate outside 1–200 is refused
//! before anything starts.

mod common;

use std::time::{Duration, Instant};

use common::Server;
use feedtrack_control::telemetry::COLUMNS;
use futures_util::StreamExt;
use serde_json::Value;

#[tokio::test]
async fn snapshots_come_at_the_configured_rate_with_every_telemetry_column() {
    let server = Server::start(&["--sim-park", "paper-start", "--stream-rate-hz", "10"]);
    let mut ws = server.connect_stream().await;
    let t0 = Instant::now();
    let (mut snapshots, mut last) = (0, Value::Null);
    while t0.elapsed() < Duration::from_secs(2) {
        let m = tokio::time::timeout(Duration::from_secs(5), ws.next())
            .await
            .expect("a message in time")
            .unwrap()
            .unwrap();
        let m: Value = serde_json::from_str(m.into_text().unwrap().as_str()).unwrap();
        if m["type"] == "status" {
            snapshots += 1;
            last = m;
        }
    }
    // 20 expected; the bounds only rule out the default 30 Hz and a stalled publisher.
    assert!(
        (10..=30).contains(&snapshots),
        "{snapshots} snapshots in 2 s"
    );
    let telemetry = last["telemetry"].as_object().expect("a telemetry sample");
    assert_eq!(telemetry.len(), COLUMNS.len());
    for name in COLUMNS {
        assert!(telemetry.contains_key(name), "{name} missing");
    }
    // Idle but alive: the cabin hangs at the track's start, 20 m and more up.
    let z = telemetry["cabin_meas_z_m"]
        .as_f64()
        .expect("a measured cabin");
    assert!(z > 15.0, "cabin at z = {z} m");
    assert!(telemetry["loop_late_us"].is_number());
}

#[test]
fn a_stream_rate_outside_its_range_is_refused() {
    for rate in ["0", "500", "NaN", "fast"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_feedtrack"))
            .args(["serve", "--listen", "127.0.0.1:0", "--stream-rate-hz", rate])
            .output()
            .unwrap();
        assert!(!out.status.success(), "rate {rate} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--stream-rate-hz"), "{err}");
    }
}
