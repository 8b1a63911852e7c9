//! The stream's rate follows `--stream-rate-hz`, each snapshot carries the loop's latest
//! telemetry sample under the CSV's column names (`utc` as ISO 8601 text), a rate
//! outside 1–200 is refused before anything starts, and an open stream does not hold
//! the console up when it is told to stop.

use std::time::{Duration, Instant};

use crate::common::Server;
use feedtrack_control::telemetry::COLUMNS;
use futures_util::StreamExt;
use serde_json::Value;

#[tokio::test]
async fn snapshots_come_at_the_configured_rate_with_every_telemetry_column() {
    let unix_s = || {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64()
    };
    let before_s = unix_s();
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
    // The tick's instant on the console's clock, as the CSV writes it: after this test
    // began, before the snapshot was read.
    let utc = telemetry["utc"].as_str().expect("utc as text");
    let at_s = feedtrack_sky::UtcInstant::parse_iso(utc)
        .unwrap()
        .to_unix_s()
        .unwrap();
    assert!(
        utc.ends_with('Z') && before_s <= at_s && at_s <= unix_s(),
        "{utc}"
    );
}

#[tokio::test]
async fn sigterm_closes_the_open_streams_and_the_console_exits() {
    let mut server = Server::start(&[]);
    let mut ws = server.connect_stream().await;
    // The stream is open: its first messages have come.
    ws.next().await.unwrap().unwrap();
    let pid = server.child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    // The client is told the console goes away (1001), and the process ends cleanly.
    // The bound only keeps a regression from hanging the suite: a graceful shutdown
    // that waits for the open stream never ends.
    let close = tokio::time::timeout(Duration::from_secs(30), async {
        while let Some(Ok(m)) = ws.next().await {
            if let tokio_tungstenite::tungstenite::Message::Close(frame) = m {
                return frame;
            }
        }
        None
    })
    .await
    .expect("the stream is closed by the console's shutdown")
    .expect("a close frame");
    assert_eq!(u16::from(close.code), 1001, "{close:?}");
    assert_eq!(close.reason.as_str(), "the console is shutting down");
    let mut polls = 0;
    let status = loop {
        if let Some(status) = server.child.try_wait().unwrap() {
            break status;
        }
        polls += 1;
        assert!(polls < 300, "the console did not exit after SIGTERM");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert!(status.success(), "{status}");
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
