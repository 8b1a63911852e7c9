//! The store and the recorder task on a real SQLite file: a run's life from creation
//! to deletion, its CSV and Parquet files, paging, and what happens to a run cut short by a crash.

use crate::common::{assert_within_steps, paper_track};
use feedtrack_control::telemetry::COLUMNS;
use feedtrack_recorder::codec::Row;
use feedtrack_recorder::{
    NewEvent, NewRun, Outcome, Recorder, RecorderConfig, Severity, Store, export_csv,
    export_parquet,
};
use serde_json::json;

fn new_run(label: &str) -> NewRun {
    NewRun {
        label: label.into(),
        parameters: json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0}),
        profile: "sim-50m".into(),
        gains: json!({"gamma": 0.5}),
    }
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Row>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            assert_eq!(fields.len(), COLUMNS.len(), "fields in {l:.80}");
            std::array::from_fn(|c| {
                if fields[c].is_empty() {
                    f64::NAN
                } else {
                    fields[c].parse().unwrap()
                }
            })
        })
        .collect();
    (header, rows)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_is_recorded_listed_exported_and_deleted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.db");
    let store = Store::open(&path).await.unwrap();
    let (recorder, task) = Recorder::start(store.clone(), RecorderConfig::default());

    // Two earlier runs, so that paging has something to page.
    for label in ["first", "second"] {
        let id = recorder.create_run(new_run(label)).await.unwrap();
        recorder
            .finish_run(id, Outcome::Stopped, json!({}))
            .await
            .unwrap();
    }

    let samples = paper_track(3.2);
    let id = recorder.create_run(new_run("paper piece")).await.unwrap();
    recorder
        .append_event(
            id,
            NewEvent {
                t_s: Some(0.0),
                kind: "command".into(),
                severity: Severity::Info,
                message: "observation started".into(),
                details: json!({"by": "test"}),
            },
        )
        .await
        .unwrap();
    for s in &samples {
        // The channel holds them all: nothing may be dropped.
        assert!(recorder.try_append(id, s));
    }
    recorder
        .append_event(
            id,
            NewEvent {
                t_s: Some(3.1),
                kind: "alarm".into(),
                severity: Severity::Alarm,
                message: "leg 3 velocity clamped".into(),
                details: json!({"leg": 3}),
            },
        )
        .await
        .unwrap();
    let metrics = json!({"feed_pos_err_rms_mm": 0.41});
    recorder
        .finish_run(id, Outcome::Completed, metrics.clone())
        .await
        .unwrap();
    let stats = recorder.stats();
    assert_eq!(stats.samples_dropped, 0);
    // A late sample does not reopen the finished run.
    assert!(recorder.try_append(id, &samples[0]));
    recorder.flush().await.unwrap();
    let stats = recorder.stats();
    assert_eq!(stats.samples_dropped, 1);
    assert_eq!(stats.ticks_written, samples.len() as u64);
    assert_eq!(
        stats.chunks_written, 4,
        "three full chunks and the last 200 ticks"
    );
    assert_eq!(stats.last_error, None);

    let page = store.list_runs(0, 2).await.unwrap();
    assert_eq!(page.total, 3);
    assert_eq!(
        page.runs
            .iter()
            .map(|r| r.label.as_str())
            .collect::<Vec<_>>(),
        ["paper piece", "second"]
    );
    let rest = store.list_runs(2, 2).await.unwrap();
    assert_eq!(rest.runs.len(), 1);
    assert_eq!(rest.runs[0].label, "first");

    let detail = store.get_run(id).await.unwrap();
    assert_eq!(detail.run.outcome, Outcome::Completed);
    assert_eq!(detail.run.metrics, Some(metrics));
    assert_eq!(detail.run.profile, "sim-50m");
    assert_eq!(detail.run.gains, json!({"gamma": 0.5}));
    assert_eq!(detail.run.ticks, samples.len() as i64);
    assert!(detail.run.ended_at_ms.unwrap() >= detail.run.started_at_ms);
    let messages: Vec<_> = detail.events.iter().map(|e| e.message.as_str()).collect();
    assert_eq!(messages, ["observation started", "leg 3 velocity clamped"]);
    assert_eq!(detail.events[1].severity, Severity::Alarm);
    assert_eq!(detail.events[1].details, json!({"leg": 3}));
    let per_tick = detail.run.telemetry_bytes as f64 / detail.run.ticks as f64;
    println!("stored: {per_tick:.1} bytes per tick");
    assert!(per_tick <= 200.0);

    let mut csv = Vec::new();
    let rows = export_csv(&store, id, &mut csv).await.unwrap();
    assert_eq!(rows, samples.len() as u64);
    let (header, parsed) = parse_csv(std::str::from_utf8(&csv).unwrap());
    assert_eq!(header, COLUMNS);
    let want: Vec<Row> = samples.iter().map(|s| s.values()).collect();
    assert_within_steps(&want, &parsed);
    // The shortest form of a grid value is short: a tick time reads as written.
    assert!(csv.windows(6).any(|w| w == b"\n0.001"));

    assert!(matches!(
        store.delete_run(id + 100).await,
        Err(feedtrack_recorder::StoreError::NoRun(_))
    ));
    store.delete_run(id).await.unwrap();
    assert!(store.get_run(id).await.is_err());
    assert!(store.read_rows(id).await.unwrap().is_empty());
    assert_eq!(store.list_runs(0, 10).await.unwrap().total, 2);
    for table in ["telemetry_chunks", "events"] {
        // Nothing of the run is left in any table.
        let db = count_rows(&path, table, id).await;
        assert_eq!(db, 0, "{table}");
    }
    drop(recorder);
    task.await.unwrap();
}

/// A run's Parquet file holds the CSV's values: the same columns in the same order,
/// every double equal to the number its CSV field reads as, null where the field is
/// empty, in row groups of `ROW_GROUP_ROWS` rows.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_exports_as_parquet_with_the_csv_values() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    use std::io::{Seek, Write};

    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("runs.db")).await.unwrap();
    let (recorder, task) = Recorder::start(store.clone(), RecorderConfig::default());
    let id = recorder.create_run(new_run("parquet")).await.unwrap();
    // Two row groups, the second short; hardware-like empty truth columns in the tail.
    let mut samples = paper_track(10.5);
    let tail = crate::common::as_hardware(&samples[10_200..]);
    samples.splice(10_200.., tail);
    for s in &samples {
        recorder.append(id, s).await.unwrap();
    }
    recorder
        .finish_run(id, Outcome::Completed, json!({}))
        .await
        .unwrap();

    let mut csv = Vec::new();
    export_csv(&store, id, &mut csv).await.unwrap();
    let (_, csv_rows) = parse_csv(std::str::from_utf8(&csv).unwrap());
    let mut file = tempfile::tempfile().unwrap();
    let mut bytes = Vec::new();
    let rows = export_parquet(&store, id, &mut bytes).await.unwrap();
    assert_eq!(rows, samples.len() as u64);
    assert_eq!(&bytes[..4], b"PAR1");
    file.write_all(&bytes).unwrap();
    file.rewind().unwrap();

    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata();
    let groups: Vec<i64> = meta.row_groups().iter().map(|g| g.num_rows()).collect();
    let full = feedtrack_sim::parquet::ROW_GROUP_ROWS as i64;
    assert_eq!(groups, [full, samples.len() as i64 - full]);
    let names: Vec<&str> = meta
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    assert_eq!(names, COLUMNS);
    let mut n = 0;
    let mut nulls = 0;
    for (record, want) in reader.get_row_iter(None).unwrap().zip(&csv_rows) {
        let record = record.unwrap();
        for (c, (name, field)) in record.get_column_iter().enumerate() {
            match field {
                Field::Double(v) => assert_eq!(v.to_bits(), want[c].to_bits(), "{name} row {n}"),
                Field::Null => {
                    assert!(want[c].is_nan(), "{name} row {n} null, CSV {}", want[c]);
                    nulls += 1;
                }
                other => panic!("{name}: {other:?}"),
            }
        }
        n += 1;
    }
    assert_eq!(n, csv_rows.len());
    assert!(
        nulls >= 300 * 14,
        "the hardware tail's truth columns are null"
    );

    assert!(matches!(
        export_parquet(&store, id + 100, &mut Vec::new()).await,
        Err(feedtrack_recorder::StoreError::NoRun(_))
    ));
    drop(recorder);
    task.await.unwrap();
}

/// Rows of `table` for a run, through a connection of its own.
async fn count_rows(path: &std::path::Path, table: &str, run: i64) -> i64 {
    use sqlx::{Connection, Row as _};
    let mut c = sqlx::SqliteConnection::connect(&format!("sqlite:{}", path.display()))
        .await
        .unwrap();
    let sql = format!("SELECT COUNT(*) FROM {table} WHERE run_id = ?");
    sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(run)
        .fetch_one(&mut c)
        .await
        .unwrap()
        .get(0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_run_cannot_be_deleted_and_exports_what_is_committed() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("runs.db")).await.unwrap();
    let (recorder, _task) = Recorder::start(store.clone(), RecorderConfig::default());
    let id = recorder.create_run(new_run("live")).await.unwrap();
    let samples = paper_track(1.5);
    for s in &samples {
        recorder.append(id, s).await.unwrap();
    }
    // Wait until the first chunk is in; the second is still being filled.
    while recorder.stats().chunks_written < 1 {
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    assert!(matches!(
        store.delete_run(id).await,
        Err(feedtrack_recorder::StoreError::Running(_))
    ));
    let mut csv = Vec::new();
    assert_eq!(export_csv(&store, id, &mut csv).await.unwrap(), 1000);
}

/// Finished runs are deleted while another connection writes chunks back to back: a
/// delete reads before it writes, and in WAL mode a transaction that began by reading
/// cannot take the write lock once another has committed (SQLITE_BUSY), so each
/// write transaction must take the lock when it begins.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deletes_succeed_while_chunks_are_written_back_to_back() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("runs.db")).await.unwrap();
    let busy = store.create_run(&new_run("busy")).await.unwrap();
    let writer = {
        let store = store.clone();
        tokio::spawn(async move {
            for seq in 0..2000 {
                store
                    .write_chunk(busy, seq, seq as f64, 1, &[0u8; 64])
                    .await
                    .unwrap();
            }
        })
    };
    let mut deleted = 0;
    while !writer.is_finished() {
        let id = store.create_run(&new_run("short")).await.unwrap();
        store
            .finish_run(id, Outcome::Stopped, &json!({}))
            .await
            .unwrap();
        store
            .delete_run(id)
            .await
            .unwrap_or_else(|e| panic!("delete {id} after {deleted}: {e}"));
        deleted += 1;
    }
    writer.await.unwrap();
    assert!(deleted > 10, "only {deleted} deletes overlapped the writes");
}
