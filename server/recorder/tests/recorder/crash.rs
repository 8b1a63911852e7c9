//! A run cut short by a crash: a child process (this test binary, in a mode of its
//! own) records a run and aborts mid-chunk; reopening the database closes the run as
//! `aborted` with every committed chunk readable.

use std::process::Command;
use std::time::Duration;

use crate::common::{assert_within_steps, bare_run, paper_track};
use feedtrack_recorder::codec::Row;
use feedtrack_recorder::{Outcome, Recorder, RecorderConfig, Store};

/// Set in the child's environment: the database it writes to before it aborts.
const CHILD_DB: &str = "FEEDTRACK_RECORDER_CRASH_CHILD_DB";
/// Seconds of telemetry the child hands over: two whole chunks and half of a third.
const CHILD_SECONDS: f64 = 2.5;

/// The child's part; does nothing in an ordinary test run.
#[test]
fn crash_child() {
    let Some(path) = std::env::var_os(CHILD_DB) else {
        return;
    };
    let samples = paper_track(CHILD_SECONDS);
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let store = Store::open(path.as_ref()).await.unwrap();
        let (recorder, _task) = Recorder::start(store, RecorderConfig::default());
        let id = recorder.create_run(bare_run("cut short")).await.unwrap();
        for s in &samples {
            recorder.append(id, s).await.unwrap();
        }
        while recorder.stats().chunks_written < 2 {
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
        // Half a chunk is still pending: a crash now must lose only that.
        std::process::abort();
    });
}

#[test]
fn a_run_cut_short_by_a_crash_is_aborted_and_readable_up_to_its_last_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.db");
    let status = Command::new(std::env::current_exe().unwrap())
        .args([
            "crash::crash_child",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_DB, &path)
        .status()
        .unwrap();
    assert!(!status.success(), "the child was meant to abort");

    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let store = Store::open(&path).await.unwrap();
        let page = store.list_runs(0, 10).await.unwrap();
        assert_eq!(page.total, 1);
        let run = &page.runs[0];
        assert_eq!(run.outcome, Outcome::Aborted);
        assert!(run.ended_at_ms.is_some());
        assert_eq!(run.ticks, 2000);
        let detail = store.get_run(run.id).await.unwrap();
        assert!(
            detail.events.iter().any(|e| e.message.contains("aborted")),
            "{:?}",
            detail.events
        );
        let got = store.read_rows(run.id).await.unwrap();
        let want: Vec<Row> = paper_track(2.0).iter().map(|s| s.values()).collect();
        assert_within_steps(&want, &got);

        // Opening again changes nothing more.
        store.close().await;
        let again = Store::open(&path).await.unwrap();
        let detail2 = again.get_run(run.id).await.unwrap();
        assert_eq!(detail2.events.len(), detail.events.len());
        assert_eq!(detail2.run.outcome, Outcome::Aborted);
    });
}
