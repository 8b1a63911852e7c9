//! Guarded gain changes against the real binary: drive gains that make the legs ring
//! (in range, absurd) are rolled back by the loop within the guard's window, with the
//! previous gains back in `GET /gains`, an alarm with the measured value and threshold
//! and a `gains_rolled_back` entry in the run's event log; sane gains are kept.

use std::time::{Duration, Instant};

use crate::common::{
    Server, get_value, paper_observation, post_json, put_raw, settings_of, wait_for_mode,
};
use serde_json::{Value, json};

async fn start_tracking(c: &reqwest::Client, s: &Server) -> u64 {
    let (code, run) = post_json(c, s, "observations", Some(&paper_observation())).await;
    assert_eq!(code, 201, "{run}");
    wait_for_mode(c, s, "tracking", Duration::from_secs(10)).await;
    // Past the first of the settling, so the legs follow the controller.
    tokio::time::sleep(Duration::from_secs(1)).await;
    run["run_id"].as_u64().unwrap()
}

fn rollback_alarm(list: &Value) -> Option<Value> {
    list["alarms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["id"] == "gains_rolled_back")
        .cloned()
}

#[tokio::test]
async fn drive_gains_that_make_the_legs_ring_are_rolled_back_within_the_window() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let before = settings_of(&get_value(&c, &server, "gains").await);
    let run_id = start_tracking(&c, &server).await;

    // Ten times Table I's proportional gain and no damping: the drives ring at once.
    let mut absurd = before.clone();
    for k in 0..6 {
        absurd["executive"][k]["kp"] = json!(600.0);
        absurd["executive"][k]["kd"] = json!(0.0);
    }
    let (code, body) = put_raw(&c, &server, "gains", &absurd.to_string()).await;
    assert_eq!(code, 200, "in range, so accepted: {body}");
    let t0 = Instant::now();
    let alarm = loop {
        if let Some(a) = rollback_alarm(&get_value(&c, &server, "alarms").await) {
            break a;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "no rollback within the 5 s window"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(alarm["severity"], "warning");
    assert_eq!(
        alarm["state"], "unack_rtn",
        "a rollback is done when it is raised"
    );
    let message = alarm["message"].as_str().unwrap();
    assert!(
        message.contains("threshold") && message.contains(" mm"),
        "{message}"
    );
    assert_eq!(
        settings_of(&get_value(&c, &server, "gains").await),
        before,
        "the previous gains are back"
    );
    assert_eq!(
        get_value(&c, &server, "status").await["mode"],
        "tracking",
        "no fault"
    );

    // Acknowledged while the run is on: it leaves the list and lands in the run's log.
    let (code, _) = post_json(&c, &server, "alarms/gains_rolled_back/ack", None).await;
    assert_eq!(code, 200);
    assert!(rollback_alarm(&get_value(&c, &server, "alarms").await).is_none());

    let (code, _) = post_json(&c, &server, "observations/stop", None).await;
    assert_eq!(code, 200);
    wait_for_mode(&c, &server, "idle", Duration::from_secs(20)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let detail = get_value(&c, &server, &format!("runs/{run_id}")).await;
    let logged: Vec<&Value> = detail["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "gains_rolled_back")
        .collect();
    assert_eq!(logged.len(), 1, "{detail}");
    let d = &logged[0]["details"];
    assert!(
        d["value_mm"].as_f64().unwrap() > d["threshold_mm"].as_f64().unwrap(),
        "{d}"
    );
    assert!(d["after_s"].as_f64().unwrap() <= 5.0, "{d}");
    assert_eq!(
        d["new"], before,
        "logged as a change back to the previous gains"
    );
    assert_eq!(d["old"]["executive"][0]["kp"], 600.0);
    let acked = detail["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "alarm_handled" && e["details"]["state"] == "acknowledged")
        .unwrap_or_else(|| panic!("the ack is not in the run's log: {detail}"));
    assert_eq!(acked["details"]["alarm"], "gains_rolled_back");
}

#[tokio::test]
async fn sane_gains_are_kept_past_the_window() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let before = settings_of(&get_value(&c, &server, "gains").await);
    start_tracking(&c, &server).await;
    let mut sane = before.clone();
    sane["executive"][0]["kp"] = json!(50.0);
    sane["initial"][2]["kp"] = json!(0.4);
    let (code, body) = put_raw(&c, &server, "gains", &sane.to_string()).await;
    assert_eq!(code, 200, "{body}");
    tokio::time::sleep(Duration::from_secs(6)).await;
    assert_eq!(settings_of(&get_value(&c, &server, "gains").await), sane);
    assert!(rollback_alarm(&get_value(&c, &server, "alarms").await).is_none());
    assert_eq!(get_value(&c, &server, "status").await["mode"], "tracking");
}
