//! `GET /runs/{id}/series` against the real binary: the per-bucket envelope keeps every
//! tick's extremes (its max over all buckets is the CSV column's max over all rows, its
//! min the min), the bucket count is `min(points, ticks)`, and a bad query is refused.

use crate::common::Server;
use std::time::{Duration, Instant};

use feedtrack_control::telemetry::COLUMNS;
use serde_json::{Value, json};

const ASKED: [&str; 3] = [
    "feed_meas_pos_err_mm",
    "cabin_meas_pos_err_mm",
    "leg1_act_m",
];

async fn get(c: &reqwest::Client, s: &Server, path: &str) -> (u16, Value) {
    let r = c.get(s.url(path)).send().await.unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap())
}

/// A few seconds of the paper's track, stopped; returns the run's id once it is closed.
async fn short_run(c: &reqwest::Client, s: &Server) -> i64 {
    let body = json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0, "hour_angle_end_deg": 8.0,
        "feed_speed_mm_s": 5.0, "label": "series"});
    let r = c
        .post(s.url("observations"))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let run = r.json::<Value>().await.unwrap()["run_id"].as_i64().unwrap();
    tokio::time::sleep(Duration::from_secs(3)).await;
    let r = c.post(s.url("observations/stop")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let t0 = Instant::now();
    while get(c, s, &format!("runs/{run}")).await.1["outcome"] == "running" {
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "run {run} never closed"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    run
}

fn extremes(values: &[Value]) -> (f64, f64) {
    values
        .iter()
        .filter_map(Value::as_f64)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

#[tokio::test]
async fn the_series_envelope_keeps_every_ticks_extremes_and_refuses_bad_queries() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let run = short_run(&c, &server).await;
    let ticks = get(&c, &server, &format!("runs/{run}")).await.1["ticks"]
        .as_u64()
        .unwrap();
    assert!(ticks > 2000, "about 3 s at 1 kHz: {ticks}");

    // The CSV's extremes of each asked column over every row.
    let csv = c
        .get(server.url(&format!("runs/{run}/telemetry.csv")))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), COLUMNS.join(","));
    let index: Vec<usize> = ASKED
        .iter()
        .map(|a| COLUMNS.iter().position(|c| c == a).unwrap())
        .collect();
    let mut csv_lo = [f64::INFINITY; 3];
    let mut csv_hi = [f64::NEG_INFINITY; 3];
    let mut rows = 0u64;
    let mut first_t = None;
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        first_t.get_or_insert_with(|| fields[0].parse::<f64>().unwrap());
        for (k, &i) in index.iter().enumerate() {
            if let Ok(v) = fields[i].parse::<f64>() {
                csv_lo[k] = csv_lo[k].min(v);
                csv_hi[k] = csv_hi[k].max(v);
            }
        }
        rows += 1;
    }
    assert_eq!(rows, ticks);

    let (status, s) = get(
        &c,
        &server,
        &format!("runs/{run}/series?columns={}&points=50", ASKED.join(",")),
    )
    .await;
    assert_eq!(status, 200, "{s}");
    assert_eq!(s["run_id"], run);
    assert_eq!(s["ticks"], ticks);
    assert_eq!(s["points"], 50);
    assert_eq!(s["t_s"].as_array().unwrap().len(), 50);
    assert_eq!(
        s["t_s"][0].as_f64(),
        first_t,
        "the first bucket starts at the first tick"
    );
    let first: Vec<u64> = s["first_tick"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(first.len(), 50);
    assert_eq!(first[0], 0);
    assert!(
        first.windows(2).all(|w| w[1] > w[0]),
        "buckets in tick order"
    );
    let sizes: Vec<u64> = first
        .windows(2)
        .map(|w| w[1] - w[0])
        .chain([ticks - first[49]])
        .collect();
    assert!(
        sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
        "buckets of equal size: {sizes:?}"
    );
    for (k, name) in ASKED.iter().enumerate() {
        let env = &s["columns"][name];
        let (lo, _) = extremes(env["min"].as_array().unwrap());
        let (_, hi) = extremes(env["max"].as_array().unwrap());
        assert_eq!(env["min"].as_array().unwrap().len(), 50, "{name}");
        assert_eq!(env["max"].as_array().unwrap().len(), 50, "{name}");
        assert!(csv_hi[k].is_finite(), "{name} has values");
        assert_eq!(hi, csv_hi[k], "{name}: max over buckets = max over rows");
        assert_eq!(lo, csv_lo[k], "{name}: min over buckets = min over rows");
    }

    // More points than ticks: one bucket per tick.
    let (status, s) = get(
        &c,
        &server,
        &format!("runs/{run}/series?columns=feed_meas_pos_err_mm&points=10000"),
    )
    .await;
    assert_eq!(status, 200);
    assert_eq!(s["points"], ticks);
    assert_eq!(s["t_s"].as_array().unwrap().len() as u64, ticks);
    assert_eq!(
        s["columns"]["feed_meas_pos_err_mm"]["min"],
        s["columns"]["feed_meas_pos_err_mm"]["max"]
    );

    for (query, says) in [
        (
            "columns=feed_meas_pos_err_mm,no_such_column",
            "no_such_column",
        ),
        ("columns=feed_meas_pos_err_mm,feed_meas_pos_err_mm", "twice"),
        ("columns=", "empty"),
        ("columns=feed_meas_pos_err_mm&points=9", "points"),
        ("columns=feed_meas_pos_err_mm&points=10001", "points"),
        ("columns=feed_meas_pos_err_mm&points=many", "points"),
        ("columns=feed_meas_pos_err_mm&bucket=3", "bucket"),
        ("points=100", "columns"),
    ] {
        let (status, body) = get(&c, &server, &format!("runs/{run}/series?{query}")).await;
        assert_eq!(status, 400, "{query}: {body}");
        let message = body["error"].as_str().unwrap();
        assert!(message.contains(says), "{query}: {message}");
    }
    let (status, _) = get(&c, &server, "runs/999/series?columns=t_s").await;
    assert_eq!(status, 404);
    server.terminate();
}
