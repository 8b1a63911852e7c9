//! The observing schedule through the real console: entries queued over REST begin at
//! their times, in order, each a normal run; bad entries are refused and change
//! nothing; an E-stop pauses the schedule and what comes due meanwhile is skipped with
//! the reason, each said on the stream as it happens; the schedule outlives a restart, and an entry whose time passed while
//! the console was down is skipped as missed. (The rules alone, on a test clock, are the
//! service crate's `schedule::plan` tests.)

use std::time::Duration;

use crate::common::{
    Server, get_value, post_json, ra_at_zenith_now_deg, utc_iso_in, wait_for_mode, wait_for_run_end,
};

fn track(source: &serde_json::Value, duration_s: f64, label: &str) -> serde_json::Value {
    serde_json::json!({"mode": "track", "source": source, "duration_s": duration_s, "label": label})
}

fn entry(start_utc: &str, observation: serde_json::Value) -> serde_json::Value {
    serde_json::json!({"start_utc": start_utc, "observation": observation})
}

/// The entry `id` of `GET /schedule`.
async fn entry_of(c: &reqwest::Client, s: &Server, id: u64) -> serde_json::Value {
    let schedule = get_value(c, s, "schedule").await;
    schedule["entries"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == id)
        .cloned()
        .unwrap_or_else(|| panic!("no entry {id} in {schedule}"))
}

/// Polls entry `id` until its state is `state`; panics after `within`.
async fn wait_for_state(
    c: &reqwest::Client,
    s: &Server,
    id: u64,
    state: &str,
    within: Duration,
) -> serde_json::Value {
    let t0 = std::time::Instant::now();
    loop {
        let e = entry_of(c, s, id).await;
        if e["state"] == state {
            return e;
        }
        assert!(t0.elapsed() < within, "entry {id} not {state}: {e}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

async fn add(c: &reqwest::Client, s: &Server, body: &serde_json::Value) -> u64 {
    let (code, answer) = post_json(c, s, "schedule", Some(body)).await;
    assert_eq!(code, 201, "{answer}");
    assert_eq!(answer["state"], "queued", "{answer}");
    answer["id"].as_u64().unwrap()
}

/// Unix ms of an ISO instant `…Z` as the console's records write it.
fn unix_ms(iso: &str) -> i64 {
    let t = feedtrack_sky::UtcInstant::parse_iso(iso).unwrap();
    (t.to_unix_s().unwrap() * 1e3).round() as i64
}

#[tokio::test]
async fn scheduled_observations_begin_at_their_times_in_order_and_bad_entries_change_nothing() {
    let server = Server::start(&[]);
    let c = server.client();
    let source = serde_json::json!({"ra_deg": ra_at_zenith_now_deg(), "dec_deg": 25.0});
    // Queued out of order: the schedule runs them by their starts.
    let second_start = utc_iso_in(50);
    let first_start = utc_iso_in(25);
    let second = add(
        &c,
        &server,
        &entry(&second_start, track(&source, 8.0, "second")),
    )
    .await;
    let first = add(
        &c,
        &server,
        &entry(&first_start, track(&source, 8.0, "first")),
    )
    .await;

    let before = get_value(&c, &server, "schedule").await;
    assert_eq!(before["entries"].as_array().unwrap().len(), 2, "{before}");
    for (body, code, named) in [
        // Its span overlaps the first's.
        (
            entry(&utc_iso_in(28), track(&source, 8.0, "overlap")),
            409,
            "overlapping entry",
        ),
        (
            entry(
                &utc_iso_in(90),
                serde_json::json!({"mode": "track", "source": source, "duration_s": 8.0, "start_utc": "now"}),
            ),
            422,
            "give start_utc on the entry",
        ),
        (
            entry(
                &utc_iso_in(90),
                serde_json::json!({"mode": "track", "sauce": source}),
            ),
            400,
            "sauce",
        ),
        // Below the workspace: the preflight refuses it.
        (
            entry(
                &utc_iso_in(90),
                track(
                    &serde_json::json!({"ra_deg": (ra_at_zenith_now_deg() + 180.0) % 360.0, "dec_deg": -25.0}),
                    8.0,
                    "low",
                ),
            ),
            422,
            "",
        ),
        (
            entry("2020-01-01T00:00:00Z", track(&source, 8.0, "past")),
            422,
            "has passed",
        ),
        (
            entry("at nine", track(&source, 8.0, "nonsense")),
            422,
            "ISO 8601",
        ),
        (
            entry(
                &utc_iso_in(90),
                serde_json::json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0}),
            ),
            422,
            "hour_angle_end_deg",
        ),
    ] {
        let (got, answer) = post_json(&c, &server, "schedule", Some(&body)).await;
        assert_eq!(got, code, "{body} → {answer}");
        let error = answer["error"].as_str().unwrap_or_default();
        assert!(error.contains(named), "{body} → {error}");
    }
    assert_eq!(get_value(&c, &server, "schedule").await, before);

    // Each begins by itself, a normal run whose track time 0 is the entry's start.
    let first_entry = wait_for_state(&c, &server, first, "started", Duration::from_secs(40)).await;
    let first_run = first_entry["run_id"].as_u64().unwrap();
    let second_entry =
        wait_for_state(&c, &server, second, "started", Duration::from_secs(60)).await;
    let second_run = second_entry["run_id"].as_u64().unwrap();
    assert!(first_run < second_run, "{first_run} {second_run}");
    wait_for_mode(&c, &server, "idle", Duration::from_secs(60)).await;
    let mut previous_end_ms = 0;
    for (run, start, label) in [
        (first_run, &first_start, "first"),
        (second_run, &second_start, "second"),
    ] {
        let record = wait_for_run_end(&c, &server, run, Duration::from_secs(10)).await;
        assert_eq!(record["outcome"], "completed", "{record}");
        assert_eq!(record["label"], label, "{record}");
        let track_start = record["parameters"]["source"]["start_utc"]
            .as_str()
            .unwrap();
        assert_eq!(unix_ms(track_start), unix_ms(start), "{record}");
        // One at a time: this run began after the previous had ended.
        let started_ms = record["started_at_ms"].as_i64().unwrap();
        assert!(started_ms >= previous_end_ms, "{record}");
        previous_end_ms = record["ended_at_ms"].as_i64().unwrap();
        let events = &record["events"];
        assert!(
            events
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e["kind"] == "schedule_started"),
            "run {run}'s log does not say the schedule started it: {events}"
        );
    }
    let after = entry_of(&c, &server, first).await;
    assert_eq!(after["run_outcome"], "completed", "{after}");
    // A started entry is history: it cannot change.
    let gone = c
        .delete(server.url(&format!("schedule/{first}")))
        .send()
        .await
        .unwrap();
    assert_eq!(gone.status().as_u16(), 409);
}

#[tokio::test]
async fn an_estop_pauses_the_schedule_and_the_schedule_outlives_a_restart() {
    let server = Server::start(&[]);
    let db = server.db.clone();
    let c = server.client();
    // What the stream says of the schedule, until this console stops.
    let mut stream = server.connect_stream().await;
    let said = tokio::spawn(async move {
        use futures_util::StreamExt;
        let mut events = Vec::new();
        while let Some(Ok(m)) = stream.next().await {
            let tokio_tungstenite::tungstenite::Message::Text(t) = m else {
                continue;
            };
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == "event"
                && v["event"]["kind"]
                    .as_str()
                    .unwrap()
                    .starts_with("schedule_")
            {
                events.push(v["event"].clone());
            }
        }
        events
    });
    let source = serde_json::json!({"ra_deg": ra_at_zenith_now_deg(), "dec_deg": 25.0});
    let running = add(
        &c,
        &server,
        &entry(&utc_iso_in(20), track(&source, 20.0, "estopped")),
    )
    .await;
    let due_while_paused = add(
        &c,
        &server,
        &entry(&utc_iso_in(50), track(&source, 8.0, "b")),
    )
    .await;
    let later = add(
        &c,
        &server,
        &entry(&utc_iso_in(1800), track(&source, 8.0, "c")),
    )
    .await;
    // A queued entry can be removed.
    let removed = add(
        &c,
        &server,
        &entry(&utc_iso_in(1200), track(&source, 8.0, "d")),
    )
    .await;
    let gone = c
        .delete(server.url(&format!("schedule/{removed}")))
        .send()
        .await
        .unwrap();
    assert_eq!(gone.status().as_u16(), 204);

    wait_for_state(&c, &server, running, "started", Duration::from_secs(40)).await;
    wait_for_mode(&c, &server, "tracking", Duration::from_secs(10)).await;
    let (code, _) = post_json(&c, &server, "estop", None).await;
    assert_eq!(code, 200);
    let t0 = std::time::Instant::now();
    let schedule = loop {
        let s = get_value(&c, &server, "schedule").await;
        if s["paused"] == true {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(5), "not paused: {s}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(schedule["paused_reason"], "E-stop", "{schedule}");
    let (code, answer) = post_json(&c, &server, "schedule/resume", None).await;
    assert_eq!(code, 409, "resumed while E-stopped: {answer}");
    let (code, _) = post_json(&c, &server, "faults/reset", None).await;
    assert_eq!(code, 200);
    // Reset, but still paused: the entry whose time comes is skipped, saying why.
    let skipped = wait_for_state(
        &c,
        &server,
        due_while_paused,
        "skipped",
        Duration::from_secs(90),
    )
    .await;
    assert_eq!(
        skipped["reason"], "the schedule was paused (E-stop) at its start",
        "{skipped}"
    );
    assert_eq!(get_value(&c, &server, "status").await["mode"], "idle");
    let (code, answer) = post_json(&c, &server, "schedule/resume", None).await;
    assert_eq!(code, 200, "{answer}");

    // One more, due while the console is down: it would begin about 10 s from now
    // (its start less its lead and the runner's margin), and could no longer after 15 s.
    let missed = add(
        &c,
        &server,
        &entry(&utc_iso_in(21), track(&source, 8.0, "missed")),
    )
    .await;
    let added = std::time::Instant::now();
    server.terminate();
    let events = said.await.unwrap();
    let kinds: Vec<&str> = events.iter().map(|e| e["kind"].as_str().unwrap()).collect();
    let of = |kind: &str| {
        events
            .iter()
            .filter(|e| e["kind"] == kind)
            .collect::<Vec<_>>()
    };
    assert_eq!(of("schedule_changed").len(), 6, "{kinds:?}");
    assert_eq!(of("schedule_started")[0]["entry_id"], running, "{events:?}");
    assert_eq!(of("schedule_paused")[0]["reason"], "E-stop", "{events:?}");
    let skipped = of("schedule_skipped");
    assert_eq!(skipped.len(), 1, "{events:?}");
    assert_eq!(skipped[0]["entry_id"], due_while_paused);
    assert_eq!(
        skipped[0]["reason"],
        "the schedule was paused (E-stop) at its start"
    );
    assert_eq!(of("schedule_resumed").len(), 1, "{events:?}");
    // In the order they happened.
    let at = |kind: &str| kinds.iter().position(|k| *k == kind).unwrap();
    assert!(at("schedule_started") < at("schedule_paused"));
    assert!(at("schedule_paused") < at("schedule_skipped"));
    assert!(at("schedule_skipped") < at("schedule_resumed"));
    tokio::time::sleep(Duration::from_secs(17).saturating_sub(added.elapsed())).await;
    let db_arg = db.to_str().unwrap().to_string();
    let server = Server::start(&["--db", &db_arg]);
    let c = server.client();
    let entry = wait_for_state(&c, &server, missed, "skipped", Duration::from_secs(10)).await;
    assert!(
        entry["reason"].as_str().unwrap().starts_with("missed"),
        "{entry}"
    );
    let schedule = get_value(&c, &server, "schedule").await;
    assert_eq!(schedule["paused"], false, "{schedule}");
    let ids: Vec<u64> = schedule["entries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_u64().unwrap())
        .collect();
    assert_eq!(
        ids,
        vec![running, due_while_paused, missed, later],
        "{schedule}"
    );
    let first = entry_of(&c, &server, running).await;
    assert_eq!(first["state"], "started");
    assert_ne!(first["run_outcome"], "running", "{first}");
    assert_eq!(entry_of(&c, &server, later).await["state"], "queued");
}
