//! A run's event log against the real binary: the operator's commands with their
//! results, a gain change with its old and new values, the mode changes and the run's
//! start and end, listed in order by `GET /runs/{id}`; the change also reaches the
//! WebSocket stream as a `gains_changed` event.

use std::time::Duration;

use crate::common::{Server, get_value, paper_observation, post_json, settings_of, wait_for_mode};
use futures_util::StreamExt;
use serde_json::{Value, json};

/// The position of the first event matching `f`, with what it was looking for.
fn position(events: &[Value], what: &str, f: impl Fn(&Value) -> bool) -> usize {
    events
        .iter()
        .position(f)
        .unwrap_or_else(|| panic!("no {what} in {events:#?}"))
}

#[tokio::test]
async fn a_runs_commands_gain_change_and_stop_are_listed_in_order() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let ws_url = server.stream_url();
    let (mut ws, _) = tokio_tungstenite::connect_async(&ws_url).await.unwrap();

    let (code, run) = post_json(&c, &server, "observations", Some(&paper_observation())).await;
    assert_eq!(code, 201, "{run}");
    let run_id = run["run_id"].as_u64().unwrap();
    wait_for_mode(&c, &server, "tracking", Duration::from_secs(10)).await;

    let before = get_value(&c, &server, "gains").await;
    let mut change = settings_of(&before);
    change["gamma_per_s"] = json!(0.25);
    change["initial"][2]["kp"] = json!(0.4);
    let r = c
        .put(server.url("gains"))
        .json(&change)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);

    // The stream carries the change with the new gains.
    let changed = tokio::time::timeout(Duration::from_secs(5), async {
        while let Some(Ok(m)) = ws.next().await {
            let Ok(text) = m.into_text() else { continue };
            let v: Value = serde_json::from_str(&text).unwrap();
            if v["type"] == "event" && v["event"]["kind"] == "gains_changed" {
                return v["event"].clone();
            }
        }
        panic!("the stream ended");
    })
    .await
    .expect("a gains_changed event within 5 s");
    assert_eq!(changed["new"], change);
    assert_eq!(changed["old"], settings_of(&before));
    assert_eq!(changed["run_id"], run_id);

    let (code, _) = post_json(&c, &server, "observations/stop", None).await;
    assert_eq!(code, 200);
    // Refused: the stop is already under way.
    let (code, _) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 409);
    wait_for_mode(&c, &server, "idle", Duration::from_secs(20)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;

    let detail = get_value(&c, &server, &format!("runs/{run_id}")).await;
    assert_eq!(detail["outcome"], "stopped");
    let events = detail["events"].as_array().unwrap().clone();
    let kind_is = |k: &'static str| move |e: &Value| e["kind"] == k;
    let command = |name: &'static str, result: &'static str| {
        move |e: &Value| {
            e["kind"] == "command"
                && e["details"]["command"] == name
                && e["details"]["result"] == result
        }
    };
    let mode = |from: &'static str, to: &'static str| {
        move |e: &Value| {
            e["kind"] == "mode_changed" && e["details"]["from"] == from && e["details"]["to"] == to
        }
    };
    let started = position(&events, "run start", kind_is("run_started"));
    let tracking = position(&events, "idle → tracking", mode("idle", "tracking"));
    let start = position(&events, "start command", command("start", "accepted"));
    let gains = position(&events, "gain change", kind_is("gains_changed"));
    let set_gains = position(
        &events,
        "set_gains command",
        command("set_gains", "accepted"),
    );
    let stop = position(&events, "stop command", command("stop", "accepted"));
    let stopping = position(&events, "tracking → stopping", mode("tracking", "stopping"));
    let reset = position(&events, "refused reset", command("fault_reset", "refused"));
    let idle = position(&events, "stopping → idle", mode("stopping", "idle"));
    let order = [
        started, tracking, start, gains, set_gains, stopping, stop, reset, idle,
    ];
    assert!(
        order.windows(2).all(|w| w[0] < w[1]),
        "out of order {order:?}: {events:#?}"
    );
    let last = events.last().unwrap();
    assert_eq!(last["kind"], "run_ended");
    assert_eq!(last["details"]["outcome"], "stopped");
    assert_eq!(last["details"]["run_id"], run_id);
    assert_eq!(
        events.iter().filter(|e| e["kind"] == "run_started").count(),
        1
    );
    // One event, one body: the log stores what the stream sent, its kind included.
    assert_eq!(events[gains]["details"], changed);
    assert!(events.iter().all(|e| e["details"]["kind"] == e["kind"]));

    // The change's old and new values.
    let g = &events[gains]["details"];
    assert_eq!(g["old"], settings_of(&before));
    assert_eq!(g["new"], change);
    assert_eq!(events[reset]["severity"], "warning");
    assert!(
        events[reset]["details"]["reason"]
            .as_str()
            .unwrap()
            .contains("nothing to reset")
    );
    // Run time and tick on every event, increasing.
    let ticks: Vec<u64> = events
        .iter()
        .map(|e| e["details"]["tick"].as_u64().expect("a tick"))
        .collect();
    assert!(ticks.windows(2).all(|w| w[0] <= w[1]), "{ticks:?}");
    assert!(
        events
            .iter()
            .all(|e| e["t_s"].as_f64().is_some_and(|t| t >= 0.0))
    );
}

#[tokio::test]
async fn an_estop_ends_the_run_after_its_command_and_commands_while_idle_are_not_stored() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    // While idle: no run to hold them.
    let (code, _) = post_json(&c, &server, "observations/stop", None).await;
    assert_eq!(code, 409);
    let (code, run) = post_json(&c, &server, "observations", Some(&paper_observation())).await;
    assert_eq!(code, 201);
    let run_id = run["run_id"].as_u64().unwrap();
    wait_for_mode(&c, &server, "tracking", Duration::from_secs(10)).await;
    let (code, _) = post_json(&c, &server, "estop", None).await;
    assert_eq!(code, 200);
    wait_for_mode(&c, &server, "estopped", Duration::from_secs(5)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (code, _) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 200);

    let detail = get_value(&c, &server, &format!("runs/{run_id}")).await;
    let events = detail["events"].as_array().unwrap();
    let kinds: Vec<String> = events
        .iter()
        .map(|e| match e["details"]["command"].as_str() {
            Some(c) => format!("command:{c}:{}", e["details"]["result"].as_str().unwrap()),
            None => e["kind"].as_str().unwrap().to_string(),
        })
        .collect();
    assert_eq!(kinds.first().map(String::as_str), Some("run_started"));
    assert_eq!(
        kinds.last().map(String::as_str),
        Some("run_ended"),
        "{kinds:?}"
    );
    let estop = kinds
        .iter()
        .position(|k| k == "command:estop:accepted")
        .unwrap();
    assert_eq!(
        estop,
        kinds.len() - 2,
        "the E-stop just before the run's end: {kinds:?}"
    );
    assert!(
        !kinds.iter().any(|k| k.starts_with("command:stop")),
        "{kinds:?}"
    );
    assert!(
        !kinds.iter().any(|k| k.starts_with("command:fault_reset")),
        "{kinds:?}"
    );
    assert_eq!(events.last().unwrap()["details"]["outcome"], "estopped");
}
