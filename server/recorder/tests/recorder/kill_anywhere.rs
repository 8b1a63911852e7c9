//! Killed at any moment: a child process (this test binary, in a mode of its own) records
//! run after run into one database, finishing each, and is SIGKILLed at seeded random
//! moments — while the database is created, while a chunk is written, while a run is
//! finished. Every commit is fsynced (`synchronous = FULL`), so what a power cut keeps is
//! what a kill keeps. After every kill the database must open, pass SQLite's integrity
//! check, close the cut run as aborted, and hold every earlier run exactly as before.

use std::collections::BTreeMap;
use std::process::Command;
use std::time::Duration;

use crate::common::{assert_within_steps, bare_run, paper_track};
use feedtrack_recorder::codec::Row;
use feedtrack_recorder::{Outcome, Recorder, RecorderConfig, Store};

/// Set in the child's environment: the database it records into until it is killed.
const CHILD_DB: &str = "FEEDTRACK_RECORDER_KILL_CHILD_DB";
/// Seconds of telemetry per run: one whole chunk and part of a second.
const RUN_SECONDS: f64 = 1.5;

/// The child's part; does nothing in an ordinary test run.
#[test]
fn kill_child() {
    let Some(path) = std::env::var_os(CHILD_DB) else {
        return;
    };
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        // Opened first, so the earliest kills land in its creation and migrations.
        let store = Store::open(path.as_ref()).await.unwrap();
        let samples = paper_track(RUN_SECONDS);
        let (recorder, _task) = Recorder::start(store, RecorderConfig::default());
        loop {
            let id = recorder.create_run(bare_run("until killed")).await.unwrap();
            for s in &samples {
                recorder.append(id, s).await.unwrap();
            }
            recorder
                .finish_run(id, Outcome::Completed, serde_json::json!({}))
                .await
                .unwrap();
        }
    });
}

/// xorshift64*: the kill moments, the same on every run of the test.
fn moments(n: usize, mut state: u64, most_ms: u64) -> Vec<u64> {
    (0..n)
        .map(|_| {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            state.wrapping_mul(0x2545_f491_4f6c_dd1d) % most_ms
        })
        .collect()
}

async fn integrity(path: &std::path::Path) -> String {
    use sqlx::{Connection, Row as _};
    let mut c = sqlx::SqliteConnection::connect(&format!("sqlite:{}", path.display()))
        .await
        .unwrap();
    let answer: String = sqlx::query("PRAGMA integrity_check")
        .fetch_one(&mut c)
        .await
        .unwrap()
        .get(0);
    c.close().await.unwrap();
    answer
}

#[test]
fn a_database_killed_at_any_moment_opens_intact_with_every_earlier_run_kept() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.db");
    let full: Vec<Row> = paper_track(RUN_SECONDS)
        .iter()
        .map(|s| s.values())
        .collect();
    // Early moments catch the creation and migrations; later ones land anywhere in a run.
    let mut delays = moments(4, 0x9e37_79b9_7f4a_7c15, 60);
    delays.extend(moments(10, 0xd1b5_4a32_d192_ed03, 2500));
    let rt = tokio::runtime::Runtime::new().unwrap();
    // Every run seen so far: its outcome and tick count once it is no longer running.
    let mut settled: BTreeMap<i64, (Outcome, i64)> = BTreeMap::new();
    let mut aborted = 0;
    for (kill, delay_ms) in delays.iter().enumerate() {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args([
                "kill_anywhere::kill_child",
                "--exact",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CHILD_DB, &path)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(*delay_ms));
        child.kill().unwrap();
        child.wait().unwrap();
        if !path.exists() {
            continue; // killed before the file was made
        }
        rt.block_on(async {
            let store = Store::open(&path)
                .await
                .unwrap_or_else(|e| panic!("kill {kill} after {delay_ms} ms: {e}"));
            assert_eq!(integrity(&path).await, "ok", "kill {kill}");
            let page = store.list_runs(0, 500).await.unwrap();
            for run in &page.runs {
                assert_ne!(run.outcome, Outcome::Running, "kill {kill}: run {}", run.id);
                if let Some(before) = settled.get(&run.id) {
                    assert_eq!(
                        *before,
                        (run.outcome, run.ticks),
                        "kill {kill}: run {} changed",
                        run.id
                    );
                    continue;
                }
                // A run seen for the first time: complete, or aborted with whole chunks.
                let rows = store.read_rows(run.id).await.unwrap();
                assert_eq!(rows.len() as i64, run.ticks, "kill {kill}: run {}", run.id);
                match run.outcome {
                    Outcome::Completed => assert_eq!(rows.len(), full.len()),
                    Outcome::Aborted => {
                        aborted += 1;
                        assert!(rows.len() <= full.len());
                    }
                    other => panic!("kill {kill}: run {} ended {other:?}", run.id),
                }
                assert_within_steps(&full[..rows.len()], &rows);
                settled.insert(run.id, (run.outcome, run.ticks));
            }
            store.close().await;
        });
    }
    eprintln!("{} runs, {aborted} cut by a kill", settled.len());
    assert!(
        settled.len() >= 5,
        "only {} runs were recorded",
        settled.len()
    );
    assert!(aborted >= 3, "only {aborted} kills cut a run");
}
