//! Events are never lost on the way to stream clients: while a stalled client's queue
//! overflows and it is cut off with a close frame (after every event it was sent, in
//! order), a reading client gets every event with consecutive sequence numbers, and
//! the snapshots carry the whole alarm list to resync from.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::common::{Server, get_value, post_json};
use futures_util::StreamExt;
use serde_json::Value;
use tokio_tungstenite::tungstenite::Message;

/// E-stop and reset cycles at most: each makes a handful of events (commands, mode
/// changes, the E-stop alarm and the overall state). The stalled client is cut off
/// once the kernel's socket buffers and then its event queue are full: seconds.
const MAX_CYCLES: usize = 3000;

async fn overflowed(c: &reqwest::Client, s: &Server) -> f64 {
    let metrics = c
        .get(s.root() + "metrics")
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    metrics
        .lines()
        .find_map(|l| l.strip_prefix("feedtrack_stream_clients_overflowed_total "))
        .expect("the counter is exported")
        .parse()
        .unwrap()
}

/// What the reading client saw.
#[derive(Default)]
struct Seen {
    first: Option<u64>,
    seqs: Vec<u64>,
    estops: usize,
    snapshot_alarms: Option<Value>,
}

#[tokio::test]
async fn a_stalled_client_is_cut_off_while_a_reading_one_misses_no_event() {
    let server = Server::start(&["--stream-rate-hz", "200"]);
    let c = server.client();

    // The stalled client: a tiny receive buffer and nobody reading it.
    let socket = tokio::net::TcpSocket::new_v4().unwrap();
    socket.set_recv_buffer_size(4096).unwrap();
    let addr = server
        .stream_url()
        .trim_start_matches("ws://")
        .split('/')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let tcp = socket.connect(addr).await.unwrap();
    let (mut stalled, _) = tokio_tungstenite::client_async(server.stream_url(), tcp)
        .await
        .unwrap();

    let mut reader = server.connect_stream().await;
    let done = Arc::new(AtomicBool::new(false));
    let finished = done.clone();
    let collect = tokio::spawn(async move {
        let mut seen = Seen::default();
        while !finished.load(Ordering::Relaxed) {
            let m = tokio::time::timeout(Duration::from_secs(3), reader.next())
                .await
                .expect("the reading client is never starved")
                .unwrap()
                .unwrap();
            let Message::Text(t) = m else { continue };
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            match v["type"].as_str().unwrap() {
                "hello" => seen.first = v["next_seq"].as_u64(),
                "event" => {
                    seen.seqs.push(v["seq"].as_u64().unwrap());
                    if v["event"]["kind"] == "mode_changed" && v["event"]["to"] == "estopped" {
                        seen.estops += 1;
                    }
                }
                "status" => {
                    assert!(v["event_seq"].is_u64(), "{v}");
                    seen.snapshot_alarms = Some(v["alarms"].clone());
                }
                other => panic!("unknown message {other}"),
            }
        }
        seen
    });

    let mut cycles = 0;
    while overflowed(&c, &server).await < 1.0 {
        assert!(cycles < MAX_CYCLES, "the stalled client was never cut off");
        for _ in 0..10 {
            assert_eq!(post_json(&c, &server, "estop", None).await.0, 200);
            assert_eq!(post_json(&c, &server, "faults/reset", None).await.0, 200);
        }
        cycles += 10;
    }
    // The last cycle's E-stop alarm stays, unacknowledged and returned to normal.
    tokio::time::sleep(Duration::from_millis(300)).await;
    done.store(true, Ordering::Relaxed);

    let seen = collect.await.unwrap();
    let first = seen.first.expect("a hello first");
    assert_eq!(
        seen.estops, cycles,
        "every E-stop reached the reading client"
    );
    assert!(seen.seqs.len() > 4 * cycles, "{} events", seen.seqs.len());
    for (k, s) in seen.seqs.iter().enumerate() {
        assert_eq!(*s, first + k as u64, "a gap in the sequence at {k}");
    }
    let alarms = seen.snapshot_alarms.expect("snapshots came");
    assert!(
        alarms
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a["id"] == "estop" && a["state"] == "unack_rtn"),
        "{alarms}"
    );

    // The stalled client now reads: in-order events, then the close that tells it to
    // resync; never a gap.
    let mut last = None;
    let mut close = None;
    let until = tokio::time::Instant::now() + Duration::from_secs(30);
    while let Ok(Some(m)) = tokio::time::timeout_at(until, stalled.next()).await {
        match m {
            Ok(Message::Text(t)) => {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                if v["type"] == "event" {
                    let s = v["seq"].as_u64().unwrap();
                    if let Some(l) = last {
                        assert_eq!(s, l + 1, "the stalled client saw a gap");
                    }
                    last = Some(s);
                }
            }
            Ok(Message::Close(f)) => {
                close = f;
                break;
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    let close = close.expect("a close frame");
    assert_eq!(u16::from(close.code), 4000, "{close:?}");
    assert!(close.reason.contains("resync"), "{close:?}");
    let total = seen.seqs.len() as u64;
    assert!(
        last.is_some_and(|l| l < first + total - 1),
        "it was cut off before the end: {last:?}"
    );
    assert_eq!(get_value(&c, &server, "status").await["mode"], "idle");
}
