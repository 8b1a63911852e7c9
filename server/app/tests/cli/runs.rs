//! Runs stored by the real binary in a temporary SQLite file: a stopped observation is
//! listed with its metrics, exports every stored tick as CSV and as Parquet with the
//! telemetry columns,
//! survives a restart, and a SIGKILL mid-run leaves it aborted but readable.

use crate::common::{Server, get_value, wait_for_mode};
use std::path::Path;
use std::time::{Duration, Instant};

use feedtrack_control::telemetry::COLUMNS;
use serde_json::{Value, json};

fn start(db: &Path) -> Server {
    Server::start(&["--sim-park", "paper-start", "--db", db.to_str().unwrap()])
}

async fn start_paper(c: &reqwest::Client, s: &Server, label: &str) -> i64 {
    let body = json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0, "hour_angle_end_deg": 8.0,
        "feed_speed_mm_s": 5.0, "label": label});
    let r = c
        .post(format!("{}observations", s.base))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    r.json::<Value>().await.unwrap()["run_id"].as_i64().unwrap()
}

#[tokio::test]
async fn runs_are_stored_exported_kept_across_restarts_and_aborted_by_a_crash() {
    let dir = crate::common::temp_dir("runs");
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("runs.db");
    let server = start(&db);
    let c = server.client();
    let run = start_paper(&c, &server, "first").await;
    // Past the 5 s of settling, into the track.
    tokio::time::sleep(Duration::from_secs(7)).await;
    let r = c
        .post(format!("{}observations/stop", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    wait_for_mode(&c, &server, "idle", Duration::from_secs(15)).await;
    // The run is closed by the recorder a moment after the loop reports its end.
    let t0 = Instant::now();
    let detail = loop {
        let d = get_value(&c, &server, &format!("runs/{run}")).await;
        if d["outcome"] != "running" || t0.elapsed() > Duration::from_secs(5) {
            break d;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(detail["outcome"], "stopped", "{detail}");
    assert_eq!(detail["label"], "first");
    let ticks = detail["ticks"].as_i64().unwrap();
    assert!(ticks > 6500, "about 7 s at 1 kHz stored: {ticks}");
    assert!(
        detail["metrics"]["feed_true_pos_err_mm"]["rms"]
            .as_f64()
            .unwrap()
            > 0.0,
        "{detail}"
    );
    let bytes = detail["telemetry_bytes"].as_f64().unwrap();
    assert!(
        bytes / (ticks as f64) < 200.0,
        "{} B/tick",
        bytes / ticks as f64
    );

    let page = get_value(&c, &server, "runs?offset=0&limit=10").await;
    assert_eq!(page["total"], 1);
    assert_eq!(page["runs"][0]["id"], run);
    let bad = c
        .get(format!("{}runs?limit=0", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(bad.status(), 400);
    let missing = c
        .get(format!("{}runs/999", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(missing.status(), 404);

    let csv = c
        .get(format!("{}runs/{run}/telemetry.csv", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status(), 200);
    let text = csv.text().await.unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), COLUMNS.join(","));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as i64, ticks, "every stored tick exported");
    for row in rows.iter().step_by(500) {
        assert_eq!(row.split(',').count(), COLUMNS.len());
    }
    // Every row carries track time, one period apart, from the settling (negative)
    // through the stop: no jump to the loop's own clock at either end.
    let t: Vec<f64> = rows
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(t[0] < -4.0, "first row at t = {} s", t[0]);
    assert!(
        *t.last().unwrap() > 1.0,
        "last row at t = {} s",
        t.last().unwrap()
    );
    for w in t.windows(2) {
        let step = w[1] - w[0];
        assert!(
            (step - 1e-3).abs() < 1e-4,
            "step of {step} s after t = {} s",
            w[0]
        );
    }
    // The same rows as Parquet (their values: tools/parquet-roundtrip.py, pyarrow).
    let parquet = c
        .get(format!("{}runs/{run}/telemetry.parquet", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(parquet.status(), 200);
    assert_eq!(
        parquet.headers()["content-type"],
        "application/vnd.apache.parquet"
    );
    let bytes = parquet.bytes().await.unwrap();
    assert!(bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"));
    let file = crate::common::temp_dir("runs-parquet");
    std::fs::write(&file, &bytes).unwrap();
    {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let reader = SerializedFileReader::new(std::fs::File::open(&file).unwrap()).unwrap();
        assert_eq!(reader.metadata().file_metadata().num_rows(), ticks);
    }
    std::fs::remove_file(&file).unwrap();
    let missing = c
        .get(format!("{}runs/999/telemetry.parquet", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(missing.status(), 404);
    server.terminate();

    // A restart finds the run; a crash mid-run leaves it aborted with what was stored.
    let server = start(&db);
    assert_eq!(get_value(&c, &server, "runs").await["total"], 1);
    let crashed = start_paper(&c, &server, "crashed").await;
    tokio::time::sleep(Duration::from_secs(4)).await;
    server.kill();
    let server = start(&db);
    let detail = get_value(&c, &server, &format!("runs/{crashed}")).await;
    assert_eq!(detail["outcome"], "aborted", "{detail}");
    assert!(
        detail["ticks"].as_i64().unwrap() >= 2000,
        "whole chunks before the kill: {detail}"
    );
    let del = c
        .delete(format!("{}runs/{run}", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(del.status(), 204);
    assert_eq!(get_value(&c, &server, "runs").await["total"], 1);
    server.terminate();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test]
async fn a_second_console_on_the_same_database_is_refused_and_the_first_ones_run_goes_on() {
    let dir = crate::common::temp_dir("writer");
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("runs.db");
    let first = start(&db);
    let c = first.client();
    let run = start_paper(&c, &first, "live").await;

    // Without the lock the second console's start-up closed this live run as aborted.
    let mut second = crate::common::command_in(&[])
        .args([
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--sim-park",
            "paper-start",
            "--db",
        ])
        .arg(&db)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let t0 = Instant::now();
    while second.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(30) {
            second.kill().unwrap();
            panic!("a second console on the same database started and kept running");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let second = second.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is in use by another feedtrack serve")
            && stderr.contains(&format!("(process {})", first.child.id())),
        "{stderr}"
    );
    assert!(
        !String::from_utf8_lossy(&second.stdout).contains("serving"),
        "the second console never served"
    );
    let detail = get_value(&c, &first, &format!("runs/{run}")).await;
    assert_eq!(detail["outcome"], "running", "{detail}");
    assert_ne!(get_value(&c, &first, "status").await["mode"], "idle");

    // The lock ends with its holder: the next console starts and closes the run.
    first.kill();
    let next = start(&db);
    let detail = get_value(&c, &next, &format!("runs/{run}")).await;
    assert_eq!(detail["outcome"], "aborted", "{detail}");
    next.terminate();
    std::fs::remove_dir_all(&dir).unwrap();
}
