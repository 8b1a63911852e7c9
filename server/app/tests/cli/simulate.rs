//! `feedtrack simulate` and `feedtrack profile check` run as the real binary: the
//! output folder's contents, determinism, consistency of the CSV with the report, and
//! one-line errors for bad input that leave nothing behind.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::temp_dir;

fn feedtrack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A short piece of the paper's track: 0.2° of hour angle, about 11 s at 5 mm/s.
const SHORT: [&str; 6] = [
    "--hour-angle-start-deg",
    "-8",
    "--hour-angle-end-deg",
    "-7.8",
    "--settle-s",
    "2",
];

fn simulate(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["simulate", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SHORT);
    args.extend_from_slice(extra);
    feedtrack(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

/// Column values of a CSV as f64 (NaN for an empty field).
fn csv_columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut columns = vec![Vec::new(); header.len()];
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), header.len(), "ragged row: {line}");
        for (c, f) in fields.iter().enumerate() {
            columns[c].push(if f.is_empty() {
                f64::NAN
            } else if header[c] == "utc" {
                // ISO 8601 text: Unix seconds, as the row holds them.
                feedtrack_sky::UtcInstant::parse_iso(f)
                    .unwrap()
                    .to_unix_s()
                    .unwrap()
            } else {
                f.parse().unwrap()
            });
        }
    }
    (header, columns)
}

#[test]
fn a_run_writes_its_report_telemetry_and_plots() {
    let dir = temp_dir("outputs");
    let o = simulate(&dir, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in [
        "report.json",
        "timing.json",
        "telemetry.csv",
        "position_error.svg",
        "feed_error_xyz.svg",
        "pointing_error.svg",
    ] {
        assert!(dir.join(name).is_file(), "{name} missing");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let r = report(&dir);
    assert_eq!(r["profile"], "sim-50m");
    assert_eq!(r["outcome"], "completed");
    assert_eq!(
        r["parameters"]["predictor"], "kalman",
        "the profile's predictor by default"
    );
    let ticks = r["ticks"].as_u64().unwrap();
    let duration = r["duration_s"].as_f64().unwrap();
    assert!(
        (ticks as f64 - duration * 1000.0).abs() <= 1.0,
        "{ticks} ticks for {duration} s"
    );
    let (header, cols) = csv_columns(&dir.join("telemetry.csv"));
    assert_eq!(header, feedtrack_control::telemetry::COLUMNS);
    assert_eq!(cols[0].len() as u64, ticks, "one row per tick");
    let col = |name: &str| &cols[header.iter().position(|h| h == name).unwrap()];
    // An hour-angle track has no clock: no UTC, no right ascension.
    assert!(col("utc").iter().all(|v| v.is_nan()));
    assert!(col("ra_app_deg").iter().all(|v| v.is_nan()));
    assert!(col("dec_app_deg").iter().all(|v| (v - 30.0).abs() < 1e-9));
    // The hour angle advances from the track's start towards its end.
    let h = col("hour_angle_deg");
    assert!(
        (h[0] + 8.0).abs() < 1e-6 && h[h.len() - 1] > -7.81 && h.windows(2).all(|w| w[1] >= w[0])
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_report_metrics_are_those_of_the_csv() {
    let dir = temp_dir("consistency");
    let o = simulate(
        &dir,
        &["--seed", "4", "--predictor", "paper", "--supervisor", "off"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r = report(&dir);
    assert_eq!(r["parameters"]["predictor"], "paper");
    assert_eq!(r["parameters"]["supervisor"], false);
    let (header, cols) = csv_columns(&dir.join("telemetry.csv"));
    let col = |name: &str| &cols[header.iter().position(|h| h == name).unwrap()];
    let n = col("t_s").len();
    let (mut sum_true, mut max_true, mut sum_meas) = (0.0, 0.0f64, 0.0);
    for i in 0..n {
        let d = |axis: &str| {
            col(&format!("feed_true_{axis}_m"))[i] - col(&format!("feed_des_{axis}_m"))[i]
        };
        let e = (d("x").powi(2) + d("y").powi(2) + d("z").powi(2)).sqrt() * 1e3;
        sum_true += e * e;
        max_true = max_true.max(e);
        sum_meas += col("feed_meas_pos_err_mm")[i].powi(2);
    }
    let r = report(&dir);
    let m = &r["metrics"];
    let rms_true = (sum_true / n as f64).sqrt();
    let rms_meas = (sum_meas / n as f64).sqrt();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-6);
    assert!(
        close(rms_true, m["feed_true_pos_err_mm"]["rms"].as_f64().unwrap()),
        "{rms_true} vs {m}"
    );
    assert!(close(
        max_true,
        m["feed_true_pos_err_mm"]["max"].as_f64().unwrap()
    ));
    assert!(
        close(rms_meas, m["feed_meas_pos_err_mm"]["rms"].as_f64().unwrap()),
        "{rms_meas} vs {m}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The results of a run are a function of its profile, settings and seed: every file
/// but `timing.json` (the machine's wall-clock time) is the same to the byte.
#[test]
fn the_same_seed_gives_byte_identical_results() {
    let (a, b, c) = (temp_dir("seed-a"), temp_dir("seed-b"), temp_dir("seed-c"));
    for (dir, seed) in [(&a, "9"), (&b, "9"), (&c, "10")] {
        let o = simulate(dir, &["--seed", seed]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let names = |d: &Path| {
        let mut n: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        n.sort();
        n
    };
    assert_eq!(
        names(&a),
        [
            "feed_error_xyz.svg",
            "pointing_error.svg",
            "position_error.svg",
            "report.json",
            "telemetry.csv",
            "timing.json"
        ]
    );
    for name in names(&a).iter().filter(|n| *n != "timing.json") {
        let read = |d: &Path| std::fs::read(d.join(name)).unwrap();
        assert!(read(&a) == read(&b), "same seed, different {name}");
    }
    let read = |d: &Path, name: &str| std::fs::read(d.join(name)).unwrap();
    assert!(
        read(&a, "telemetry.csv") != read(&c, "telemetry.csv"),
        "different seeds, same telemetry"
    );
    assert!(
        read(&a, "report.json") != read(&c, "report.json"),
        "different seeds, same report"
    );
    let timing: serde_json::Value = serde_json::from_slice(&read(&a, "timing.json")).unwrap();
    let (wall_s, speed) = (
        timing["wall_s"].as_f64().unwrap(),
        timing["speed_vs_real_time"].as_f64().unwrap(),
    );
    let duration_s = report(&a)["duration_s"].as_f64().unwrap();
    println!("{duration_s} s of track in {wall_s} s ({speed:.0}× real time)");
    assert!(wall_s.is_finite() && (speed * wall_s - duration_s).abs() < 1e-9 * duration_s);
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// `--format parquet` writes telemetry.parquet instead of telemetry.csv, with the same
/// rows and values (tools/parquet-roundtrip.py checks them again with pyarrow), and
/// the same report.
#[test]
fn parquet_telemetry_has_the_csv_rows_and_the_report_is_the_same() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    let (a, b) = (temp_dir("format-csv"), temp_dir("format-parquet"));
    let o = simulate(&a, &["--seed", "3", "--format", "csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = simulate(&b, &["--seed", "3", "--format", "parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!b.join("telemetry.csv").exists() && !a.join("telemetry.parquet").exists());
    let read = |d: &Path| std::fs::read(d.join("report.json")).unwrap();
    assert!(
        read(&a) == read(&b),
        "the report does not depend on the format"
    );

    let (header, cols) = csv_columns(&a.join("telemetry.csv"));
    let file = std::fs::File::open(b.join("telemetry.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata().file_metadata();
    assert_eq!(meta.num_rows() as usize, cols[0].len());
    let names: Vec<&str> = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    assert_eq!(names, header);
    for (i, record) in reader.get_row_iter(None).unwrap().enumerate() {
        for (c, (name, field)) in record.unwrap().get_column_iter().enumerate() {
            let want = cols[c][i];
            match field {
                Field::Double(v) => assert_eq!(v.to_bits(), want.to_bits(), "{name} row {i}"),
                Field::Null => assert!(want.is_nan(), "{name} row {i}"),
                other => panic!("{name}: {other:?}"),
            }
        }
    }
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

fn assert_one_line_error(o: &Output, needle: &str) {
    assert!(!o.status.success());
    let err = stderr(o);
    assert!(err.contains(needle), "expected {needle:?} in {err:?}");
}

#[test]
fn bad_flag_values_are_refused_by_name() {
    let dir = temp_dir("bad-flags");
    let d = dir.to_str().unwrap();
    let o = feedtrack(&["simulate", "--out", d, "--predictor", "magic"]);
    assert_one_line_error(&o, "magic");
    let o = feedtrack(&["simulate", "--out", d, "--supervisor", "maybe"]);
    assert_one_line_error(&o, "maybe");
    let o = feedtrack(&["simulate", "--out", d, "--feed-speed-mm-s", "-3"]);
    assert_one_line_error(&o, "feed-speed-mm-s");
    let o = feedtrack(&["simulate", "--out", d, "--wind-m-s", "nan"]);
    assert_one_line_error(&o, "wind-m-s");
    let o = feedtrack(&["simulate", "--out", d, "--wind-m-s", "-2"]);
    assert_one_line_error(&o, "wind-m-s");
    let o = feedtrack(&["simulate", "--out", d, "--format", "xml"]);
    assert_one_line_error(&o, "xml");
    assert!(!dir.exists(), "nothing written for a refused command line");
}

#[test]
fn an_unreachable_track_is_refused_and_writes_nothing() {
    let dir = temp_dir("unreachable");
    let d = dir.to_str().unwrap();
    // Hour angle beyond ±180°.
    let o = feedtrack(&["simulate", "--out", d, "--hour-angle-end-deg", "200"]);
    assert_one_line_error(&o, "hour angle");
    assert!(!dir.exists());
    // 55° from the zenith: beyond what the machine is built for.
    let o = feedtrack(&[
        "simulate",
        "--out",
        d,
        "--declination-deg",
        "-30",
        "--hour-angle-start-deg",
        "-5",
        "--hour-angle-end-deg",
        "5",
    ]);
    assert_one_line_error(&o, "zenith angle at hour angle -5.000 deg");
    // 35° from the zenith: inside the build, but no tension-only balance holds the
    // cabin there.
    let o = feedtrack(&[
        "simulate",
        "--out",
        d,
        "--declination-deg",
        "-10",
        "--hour-angle-start-deg",
        "-1",
        "--hour-angle-end-deg",
        "1",
    ]);
    assert_one_line_error(&o, "cable workspace at hour angle -1.000 deg");
    assert!(!dir.join("report.json").exists() && !dir.join("telemetry.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_output_folder_is_refused() {
    let parent = temp_dir("readonly");
    std::fs::create_dir_all(&parent).unwrap();
    let file = parent.join("not-a-folder");
    std::fs::write(&file, b"x").unwrap();
    let o = simulate(&file.join("out"), &[]);
    assert_one_line_error(&o, "output folder");
    std::fs::remove_dir_all(&parent).unwrap();
}

#[test]
fn profile_check_lists_every_problem_with_its_key() {
    let dir = temp_dir("profile");
    std::fs::create_dir_all(&dir).unwrap();
    let good = concat!(env!("CARGO_MANIFEST_DIR"), "/../profiles/sim-50m.toml");
    let o = feedtrack(&["profile", "check", good]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(good).unwrap();
    let bad = text
        .replace("stroke_m = 0.254", "stroke_m = -0.254")
        .replace("predictor = \"kalman\"", "predictor = \"magic\"")
        .replace(
            "tracker = { kind = \"sim\" }",
            "tracker = { kind = \"laser9000\" }",
        )
        .replace("turbulence_intensity = 0.2", "turbulence_intensity = -0.2");
    let path = dir.join("bad.toml");
    std::fs::write(&path, bad).unwrap();
    let o = feedtrack(&["profile", "check", path.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(!o.status.success());
    for key in [
        "stewart.stroke_m",
        "control.predictor",
        "drivers.tracker.kind",
        "sim.wind.turbulence_intensity",
    ] {
        assert!(err.contains(key), "{key} not named in {err}");
    }
    let typo = text.replace("rate_hz = 1000.0", "rate_hz = 1000.0\nrate_hertz = 5");
    std::fs::write(&path, typo).unwrap();
    let o = feedtrack(&["profile", "check", path.to_str().unwrap()]);
    assert_one_line_error(&o, "rate_hertz");
    std::fs::remove_dir_all(&dir).unwrap();
}
