//! The store fails clearly on a database it cannot write, and the recorder keeps
//! taking samples when the disk is full, so the loop never stops for the disk.

use std::path::Path;
use std::process::Command;

use crate::common::paper_track;
use feedtrack_recorder::{NewRun, Recorder, RecorderConfig, Store, StoreError, StoreOptions};

fn run() -> NewRun {
    NewRun {
        label: "x".into(),
        parameters: serde_json::json!({}),
        profile: "sim-50m".into(),
        gains: serde_json::json!({}),
    }
}

#[tokio::test]
async fn a_missing_folder_is_a_clear_open_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/folder/runs.db");
    let e = Store::open(&path).await.unwrap_err();
    assert!(matches!(e, StoreError::Open { .. }), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains("cannot open the run database") && text.contains("runs.db"),
        "{text}"
    );
}

/// Makes `path` unwritable even for root, which ignores permission bits; returns a
/// guard that undoes it, or `None` when the file system cannot.
fn make_read_only(path: &Path) -> Option<impl Drop> {
    let mut perm = std::fs::metadata(path).unwrap().permissions();
    perm.set_readonly(true);
    std::fs::set_permissions(path, perm).unwrap();
    struct Immutable(std::path::PathBuf, bool);
    impl Drop for Immutable {
        fn drop(&mut self) {
            if self.1 {
                let _ = Command::new("chattr").arg("-i").arg(&self.0).status();
            }
        }
    }
    if std::fs::OpenOptions::new().write(true).open(path).is_err() {
        return Some(Immutable(path.to_owned(), false));
    }
    // Privileged: the immutable attribute holds for root as well.
    let ok = Command::new("chattr")
        .arg("+i")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success());
    let guard = Immutable(path.to_owned(), ok);
    let writable = std::fs::OpenOptions::new().write(true).open(path).is_ok();
    (ok && !writable).then_some(guard)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_read_only_database_file_is_refused_with_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.db");
    let store = Store::open(&path).await.unwrap();
    let id = store.create_run(&run()).await.unwrap();
    // No run left open: the open itself must find out that it cannot write.
    store
        .finish_run(
            id,
            feedtrack_recorder::Outcome::Completed,
            &serde_json::json!({}),
        )
        .await
        .unwrap();
    store.close().await;
    // Without the WAL's side files the next open must write to the file itself.
    for side in ["runs.db-wal", "runs.db-shm"] {
        let _ = std::fs::remove_file(dir.path().join(side));
    }
    let Some(_guard) = make_read_only(&path) else {
        panic!(
            "cannot make {} read-only on this file system",
            path.display()
        );
    };
    let e = Store::open(&path).await.unwrap_err();
    let text = e.to_string();
    println!("{text}");
    assert!(
        matches!(
            e,
            StoreError::Open { .. } | StoreError::Migrate { .. } | StoreError::ReadOnly(_)
        ),
        "{e:?}"
    );
    assert!(text.contains("read") && text.contains("only"), "{text}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_database_loses_chunks_counted_and_keeps_taking_samples() {
    let dir = tempfile::tempdir().unwrap();
    let options = StoreOptions {
        max_size_bytes: Some(256 * 1024),
    };
    let store = Store::open_with(&dir.path().join("runs.db"), options)
        .await
        .unwrap();
    let (recorder, _task) = Recorder::start(store.clone(), RecorderConfig::default());
    let id = recorder.create_run(run()).await.unwrap();
    let samples = paper_track(4.0);
    for s in &samples {
        assert!(
            recorder.try_append(id, s),
            "the recorder must keep taking samples"
        );
    }
    recorder.flush().await.ok();
    let stats = recorder.stats();
    assert!(stats.chunks_failed >= 1, "{stats:?}");
    assert_eq!(stats.chunks_written + stats.chunks_failed, 4, "{stats:?}");
    let error = stats.last_error.unwrap();
    assert!(error.contains("full"), "{error}");
    // Reading still works, and what was committed is whole.
    let rows = store.read_rows(id).await.unwrap();
    assert_eq!(rows.len() as u64, stats.chunks_written * 1000);
}
