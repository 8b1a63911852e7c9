//! Fault injection through `POST /api/v1/faults` on the real binary: a tracker
//! drop-out during an observation, and requests that are refused and change nothing.

use std::time::{Duration, Instant};

use crate::common::{Server, get_value, paper_observation, post_json, wait_for_mode};
use serde_json::{Value, json};

#[tokio::test]
async fn a_tracker_dropout_during_an_observation_faults_and_resets_only_once_it_is_over() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let (code, body) = post_json(&c, &server, "observations", Some(&paper_observation())).await;
    assert_eq!(code, 201, "{body}");
    wait_for_mode(&c, &server, "tracking", Duration::from_secs(10)).await;
    // Let the platform settle on the track before the beam is blocked.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (code, body) = post_json(
        &c,
        &server,
        "faults",
        Some(&json!({"kind": "tracker_dropout", "duration_s": 4.0})),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    let injected = Instant::now();
    assert_eq!(body["faults"][0]["kind"], "tracker_dropout");
    assert_eq!(body["faults"][0]["state"], "active");
    let st = wait_for_mode(&c, &server, "fault", Duration::from_secs(2)).await;
    let reason = st["fault"].as_str().unwrap();
    assert!(reason.contains("cabin measurement is"), "{reason}");
    // The controlled stop runs, then the machine holds; while the beam is blocked a
    // reset is refused and nothing changes.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let (code, body) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 409, "{body}");
    // The refusal came while the drop-out lasted: the loop still lists it as active.
    let listed = get_value(&c, &server, "faults").await;
    assert_eq!(listed["faults"][0]["state"], "active", "{listed}");
    eprintln!(
        "reset refused {:?} into the 4 s drop-out",
        injected.elapsed()
    );
    assert!(
        body["error"]
            .as_str()
            .unwrap()
            .contains("the cause persists"),
        "{body}"
    );
    assert_eq!(get_value(&c, &server, "status").await["mode"], "fault");
    // Once the drop-out is over (the loop lists no fault) the tracker is fresh again and
    // the reset goes through.
    let mut polls = 0;
    loop {
        let listed = get_value(&c, &server, "faults").await;
        if listed["faults"] == json!([]) {
            break;
        }
        assert_eq!(listed["faults"][0]["state"], "active", "{listed}");
        polls += 1;
        assert!(polls < 200, "the 4 s drop-out still listed: {listed}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    // The tracker's next samples arrive within a few of its periods.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (code, body) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 200, "{body}");
    assert_eq!(get_value(&c, &server, "status").await["mode"], "idle");
    // The run ended as faulted, with the fault in its log.
    let runs = get_value(&c, &server, "runs").await;
    let run = &runs["runs"][0];
    assert_eq!(run["outcome"], "faulted", "{run}");
}

#[tokio::test]
async fn bad_fault_requests_are_refused_with_their_field_and_change_nothing() {
    let server = Server::start(&[]);
    let c = server.client();
    let post = |body: Value| {
        let (c, server) = (&c, &server);
        async move { post_json(c, server, "faults", Some(&body)).await }
    };
    for (body, code, field) in [
        (
            json!({"kind": "gust", "duration_s": 1.0, "force": 3}),
            400,
            "force",
        ),
        (json!({"kind": "winch_stop"}), 400, "duration_s"),
        (
            json!({"kind": "earthquake", "duration_s": 1.0}),
            422,
            "kind",
        ),
        (
            json!({"kind": "actuator_stall", "leg": 7, "duration_s": 1.0}),
            422,
            "leg",
        ),
        (
            json!({"kind": "actuator_stall", "duration_s": 1.0}),
            422,
            "leg",
        ),
        (
            json!({"kind": "winch_stop", "winch": 1, "leg": 2, "duration_s": 1.0}),
            422,
            "leg",
        ),
        (
            json!({"kind": "tracker_dropout", "duration_s": -1.0}),
            422,
            "duration_s",
        ),
        (
            json!({"kind": "gust", "force_n": [0, 0, 1], "rise_s": 2.0, "duration_s": 1.0}),
            422,
            "rise_s",
        ),
        (
            json!({"kind": "encoder_loss", "leg": 1, "reading": "zero", "duration_s": 1.0}),
            422,
            "reading",
        ),
        // A track time needs a run.
        (
            json!({"kind": "tracker_dropout", "start_s": 10.0, "duration_s": 1.0}),
            409,
            "run",
        ),
    ] {
        let (got, answer) = post(body.clone()).await;
        assert_eq!(got, code, "{body} → {answer}");
        let message = answer["error"].as_str().unwrap_or_default();
        assert!(message.contains(field), "{body} → {message}");
        assert_eq!(get_value(&c, &server, "faults").await["faults"], json!([]));
    }
    // The table holds sixteen; the seventeenth is a conflict and changes nothing.
    let harmless = json!({"kind": "tracker_noise", "sigma_mm": 0.0, "duration_s": 600.0});
    for _ in 0..16 {
        assert_eq!(post(harmless.clone()).await.0, 201);
    }
    let (code, body) = post(harmless.clone()).await;
    assert_eq!(code, 409, "{body}");
    assert!(body["error"].as_str().unwrap().contains("full"), "{body}");
    let listed = get_value(&c, &server, "faults").await;
    assert_eq!(listed["faults"].as_array().unwrap().len(), 16, "{listed}");
    let response = c.delete(server.url("faults")).send().await.unwrap();
    assert_eq!(response.status().as_u16(), 200);
    assert_eq!(get_value(&c, &server, "faults").await["faults"], json!([]));
    assert_eq!(get_value(&c, &server, "status").await["mode"], "idle");
}
