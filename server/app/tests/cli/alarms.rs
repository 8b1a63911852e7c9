//! The alarm list against the real binary: an E-stop is a fault alarm that follows the
//! ISA-18.2 states through acknowledgement and reset, the overall state follows it in
//! `GET /status`, shelving is bounded and ends by itself, and every bad request is
//! refused without changing the list.

use std::time::{Duration, Instant};

use crate::common::{Server, get_value, post_json, wait_for_mode};
use serde_json::{Value, json};

fn find<'a>(list: &'a Value, id: &str) -> Option<&'a Value> {
    list["alarms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["id"] == id)
}

async fn alarms_until(
    c: &reqwest::Client,
    s: &Server,
    what: &str,
    ok: impl Fn(&Value) -> bool,
) -> Value {
    let t0 = Instant::now();
    loop {
        let l = get_value(c, s, "alarms").await;
        if ok(&l) {
            return l;
        }
        assert!(t0.elapsed() < Duration::from_secs(5), "{what}: {l}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test]
async fn an_estop_is_a_fault_alarm_that_leaves_the_list_once_reset_and_acknowledged() {
    let server = Server::start(&[]);
    let c = server.client();
    let before = get_value(&c, &server, "alarms").await;
    assert_eq!(before["state"], "ok", "{before}");
    assert_eq!(get_value(&c, &server, "status").await["alarm_state"], "ok");

    let (code, _) = post_json(&c, &server, "estop", None).await;
    assert_eq!(code, 200);
    let l = alarms_until(&c, &server, "estop listed", |l| find(l, "estop").is_some()).await;
    let e = find(&l, "estop").unwrap();
    assert_eq!(e["severity"], "fault");
    assert_eq!(e["state"], "unack_active");
    assert_eq!(e["active"], true);
    assert_eq!(e["count"], 1);
    assert!(e["raised"]["tick"].as_u64().unwrap() > 0, "{e}");
    let utc = e["raised"]["utc"].as_str().unwrap();
    assert!(utc.ends_with('Z') && utc.len() == 24, "{utc}");
    assert_eq!(l["state"], "fault");
    assert_eq!(
        get_value(&c, &server, "status").await["alarm_state"],
        "fault"
    );

    // A fault cannot be shelved; nothing changes.
    let (code, body) = post_json(
        &c,
        &server,
        "alarms/estop/shelve",
        Some(&json!({"duration_s": 60})),
    )
    .await;
    assert_eq!(code, 409, "{body}");
    assert!(
        body["error"]
            .as_str()
            .unwrap()
            .contains("cannot be shelved")
    );
    assert_eq!(
        find(&get_value(&c, &server, "alarms").await, "estop").unwrap()["state"],
        "unack_active"
    );

    // Acknowledged while active: still listed, still the overall state.
    let (code, view) = post_json(&c, &server, "alarms/estop/ack", None).await;
    assert_eq!(code, 200, "{view}");
    assert_eq!(view["state"], "ack_active");
    // The acknowledgement names whoever made it: the tests sign in as the first admin.
    assert_eq!(view["acked_by"], "first-admin");
    assert!(view["acked_at"].is_string());
    let (code, _) = post_json(&c, &server, "alarms/estop/ack", None).await;
    assert_eq!(code, 409, "nothing left to acknowledge");
    assert_eq!(get_value(&c, &server, "alarms").await["state"], "fault");

    // Reset: returned to normal and acknowledged, it leaves the list.
    let (code, _) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 200);
    wait_for_mode(&c, &server, "idle", Duration::from_secs(5)).await;
    let l = alarms_until(&c, &server, "estop gone", |l| find(l, "estop").is_none()).await;
    assert_eq!(l["state"], "ok");
    assert_eq!(get_value(&c, &server, "status").await["alarm_state"], "ok");

    // A second E-stop, reset before the acknowledgement: unacknowledged, returned to
    // normal, counted twice; the acknowledgement then removes it.
    post_json(&c, &server, "estop", None).await;
    alarms_until(&c, &server, "estop again", |l| find(l, "estop").is_some()).await;
    post_json(&c, &server, "faults/reset", None).await;
    let l = alarms_until(&c, &server, "returned", |l| {
        find(l, "estop").is_some_and(|e| e["state"] == "unack_rtn")
    })
    .await;
    let e = find(&l, "estop").unwrap();
    assert_eq!(e["count"], 2);
    assert!(
        e["cleared"]["tick"].as_u64() >= e["raised"]["tick"].as_u64(),
        "{e}"
    );
    assert_eq!(
        l["state"], "ok",
        "a returned alarm does not hold the overall state"
    );
    let (code, _) = post_json(&c, &server, "alarms/estop/ack", None).await;
    assert_eq!(code, 200);
    assert!(find(&get_value(&c, &server, "alarms").await, "estop").is_none());
}

#[tokio::test]
async fn shelving_is_bounded_and_ends_by_itself_and_bad_requests_change_nothing() {
    let server = Server::start(&[]);
    let c = server.client();
    let empty = get_value(&c, &server, "alarms").await;

    for (path, body, code) in [
        ("alarms/no_such_alarm/ack", None, 404),
        (
            "alarms/no_such_alarm/shelve",
            Some(json!({"duration_s": 10})),
            404,
        ),
        ("alarms/no_such_alarm/unshelve", None, 404),
        (
            "alarms/leg_limited/shelve",
            Some(json!({"duration_s": 0})),
            422,
        ),
        (
            "alarms/leg_limited/shelve",
            Some(json!({"duration_s": -5})),
            422,
        ),
        (
            "alarms/leg_limited/shelve",
            Some(json!({"duration_s": 28801})),
            422,
        ),
        (
            "alarms/leg_limited/shelve",
            Some(json!({"duration_s": "long"})),
            400,
        ),
        (
            "alarms/leg_limited/shelve",
            Some(json!({"duration_s": 10, "by": "x"})),
            400,
        ),
        ("alarms/leg_limited/shelve", Some(json!({})), 400),
        ("alarms/leg_limited/unshelve", None, 409),
        ("alarms/leg_limited/ack", None, 409),
    ] {
        let (got, answer) = post_json(&c, &server, path, body.as_ref()).await;
        assert_eq!(got, code, "{path} {body:?}: {answer}");
        assert!(
            answer["error"].as_str().is_some_and(|e| !e.is_empty()),
            "{answer}"
        );
        assert_eq!(
            get_value(&c, &server, "alarms").await,
            empty,
            "{path} changed the list"
        );
    }

    // Shelved for a second: listed as shelved, then back to normal by itself.
    let (code, view) = post_json(
        &c,
        &server,
        "alarms/leg_limited/shelve",
        Some(&json!({"duration_s": 1.0})),
    )
    .await;
    assert_eq!(code, 200, "{view}");
    assert_eq!(view["state"], "shelved");
    assert!(view["shelved_until"].as_str().unwrap().ends_with('Z'));
    let l = get_value(&c, &server, "alarms").await;
    assert_eq!(find(&l, "leg_limited").unwrap()["state"], "shelved");
    assert_eq!(l["state"], "ok");
    alarms_until(&c, &server, "shelf expired", |l| {
        find(l, "leg_limited").is_none()
    })
    .await;

    // Shelved and unshelved by hand.
    let (code, _) = post_json(
        &c,
        &server,
        "alarms/sag_fallback/shelve",
        Some(&json!({"duration_s": 3600})),
    )
    .await;
    assert_eq!(code, 200);
    let (code, view) = post_json(&c, &server, "alarms/sag_fallback/unshelve", None).await;
    assert_eq!(code, 200, "{view}");
    assert_eq!(view["state"], "normal");
    assert_eq!(get_value(&c, &server, "alarms").await, empty);
}

#[tokio::test]
async fn a_full_database_raises_a_critical_alarm_while_the_loop_tracks_on() {
    // Room for the schema and a run's first chunks, not for seconds of telemetry.
    let server = Server::start(&["--sim-park", "paper-start", "--db-max-bytes", "262144"]);
    let c = server.client();
    let (code, health) = health_of(&server).await;
    assert_eq!(code, 200, "{health}");
    assert_eq!(health["status"], "ok", "{health}");
    assert_eq!(health["loop"]["ticking"], true, "{health}");
    assert_eq!(health["recorder"]["writing"], true, "{health}");
    assert_eq!(health["problems"], json!([]), "{health}");
    let (code, run) = post_json(
        &c,
        &server,
        "observations",
        Some(&crate::common::paper_observation()),
    )
    .await;
    assert_eq!(code, 201, "{run}");
    let t0 = Instant::now();
    let l = loop {
        let l = get_value(&c, &server, "alarms").await;
        if find(&l, "recorder_write_failed").is_some() {
            break l;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "no alarm: {l}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    let a = find(&l, "recorder_write_failed").unwrap();
    assert_eq!(a["severity"], "critical");
    assert_eq!(a["state"], "unack_active");
    assert!(a["message"].as_str().unwrap().contains("full"), "{a}");
    assert_eq!(l["state"], "alarm");
    let status = get_value(&c, &server, "status").await;
    assert_eq!(status["alarm_state"], "alarm");
    assert_eq!(status["mode"], "tracking", "the loop goes on: {status}");
    // The health check sees it too, for a load balancer or Docker: 503 naming the
    // recorder, the loop still ticking.
    let (code, health) = health_of(&server).await;
    assert_eq!(code, 503, "{health}");
    assert_eq!(health["status"], "unhealthy", "{health}");
    assert_eq!(health["recorder"]["writing"], false, "{health}");
    assert_eq!(health["loop"]["ticking"], true, "{health}");
    assert!(
        health["problems"][0]
            .as_str()
            .unwrap()
            .contains("recorder_write_failed"),
        "{health}"
    );
    assert!(
        health["recorder"]["last_error"]
            .as_str()
            .unwrap()
            .contains("full"),
        "{health}"
    );
    // Shelving a critical alarm is allowed; the overall state then no longer shows it.
    let (code, _) = post_json(
        &c,
        &server,
        "alarms/recorder_write_failed/shelve",
        Some(&json!({"duration_s": 600})),
    )
    .await;
    assert_eq!(code, 200);
    let l = get_value(&c, &server, "alarms").await;
    assert_eq!(
        find(&l, "recorder_write_failed").unwrap()["state"],
        "shelved"
    );
    assert_ne!(l["state"], "alarm", "{l}");
    // Shelving quiets the alarm, not the fault: the health check still says so.
    let (code, health) = health_of(&server).await;
    assert_eq!(code, 503, "{health}");
}

/// `GET /health` without a token, as a load balancer asks: its status and body.
async fn health_of(s: &Server) -> (u16, Value) {
    let r = reqwest::get(s.url("health")).await.unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}
