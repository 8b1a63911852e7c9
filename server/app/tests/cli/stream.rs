//! The stream's rate follows `--stream-rate-hz`, each snapshot carries the loop's latest
//! telemetry sample under the CSV's column names, and a rate outside 1–200 is refused
//! before anything starts.

use std::time::{Duration, Instant};

use crate::common::Server;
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

#[tokio::test]
async fn a_client_that_sends_data_is_told_the_stream_only_sends_and_closed() {
    use futures_util::SinkExt;
    use tokio_tungstenite::tungstenite::Message;
    let server = Server::start(&[]);
    let mut other = server.connect_stream().await;
    for message in [
        Message::Text("{\"type\": \"start\"}".into()),
        Message::Binary(vec![0u8; 16].into()),
    ] {
        let mut ws = server.connect_stream().await;
        ws.send(message).await.unwrap();
        let close = tokio::time::timeout(Duration::from_secs(5), async {
            while let Some(m) = ws.next().await {
                if let Ok(Message::Close(frame)) = m {
                    return frame;
                }
            }
            None
        })
        .await
        .expect("closed within 5 s")
        .expect("with a close frame");
        assert_eq!(u16::from(close.code), 1008);
        assert!(
            close.reason.contains("takes no messages"),
            "{}",
            close.reason
        );
    }
    // A message over the limit ends that connection without a reply.
    let mut big = server.connect_stream().await;
    let _ = big.send(Message::Text("x".repeat(100_000).into())).await;
    let ended = tokio::time::timeout(Duration::from_secs(5), async {
        while let Some(m) = big.next().await {
            if m.is_err() || matches!(m, Ok(Message::Close(_))) {
                return;
            }
        }
    })
    .await;
    assert!(ended.is_ok(), "the oversized client is still connected");
    // The others stream on.
    let t0 = Instant::now();
    let mut snapshots = 0;
    while snapshots < 3 && t0.elapsed() < Duration::from_secs(5) {
        if let Some(Ok(Message::Text(t))) = other.next().await
            && t.contains("\"type\":\"status\"")
        {
            snapshots += 1;
        }
    }
    assert_eq!(snapshots, 3);
}
