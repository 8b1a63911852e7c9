//! `feedtrack experiment stability` as the real binary: the survey's files, the points
//! where they were asked, a stable loop on the default profile, and one-line refusals
//! that write nothing (`server/sim/tests/stability.rs` checks the measurement itself).

use std::process::{Command, Output};

use crate::common::temp_dir;

fn stability(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(["experiment", "stability"])
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn a_survey_writes_its_modes_table_figure_and_timing() {
    let dir = temp_dir("stability");
    let o = stability(&[
        "--hour-angle-start-deg",
        "-8",
        "--hour-angle-end-deg",
        "-7.5",
        "--points",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in [
        "stability.md",
        "stability.json",
        "stability.svg",
        "timing.json",
    ] {
        assert!(dir.join(name).is_file(), "{name} missing");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stability.json")).unwrap())
            .unwrap();
    assert_eq!(report["profile"], "sim-50m");
    let points = report["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    let h: Vec<f64> = points
        .iter()
        .map(|p| p["hour_angle_deg"].as_f64().unwrap())
        .collect();
    assert!(
        h[0] >= -8.0 && h[0] < -7.99 && h[1] > h[0] && h[1] < -7.5,
        "{h:?}"
    );
    for p in points {
        let least = &p["least_damped_closed_loop"];
        let (f, zeta) = (
            least["frequency_hz"].as_f64().unwrap(),
            least["damping_ratio"].as_f64().unwrap(),
        );
        // The default profile's loop is stable here, its least damped mode a sway of
        // about 2 Hz (server/sim/tests/stability.rs measures the margin).
        assert!(zeta > 0.02 && zeta < 0.2, "{least}");
        assert!(f > 0.5 && f < 10.0, "{least}");
        // The least damped is the least damped of the modes that count.
        let min_share = report["min_share"].as_f64().unwrap();
        for m in p["closed_loop"].as_array().unwrap() {
            if m["share"].as_f64().unwrap() >= min_share {
                assert!(m["damping_ratio"].as_f64().unwrap() >= zeta);
            }
        }
    }
    let table = std::fs::read_to_string(dir.join("stability.md")).unwrap();
    assert_eq!(
        table.lines().filter(|l| l.contains("° | ")).count(),
        2,
        "one row per point: {table}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_options_are_refused_by_name_and_write_nothing() {
    let dir = temp_dir("stability-refused");
    let out = dir.to_str().unwrap();
    for (args, needle) in [
        (vec!["--points", "0", "--out", out], "--points"),
        (vec!["--window-s", "0.5", "--out", out], "--window-s"),
        (
            vec![
                "--hour-angle-start-deg",
                "1",
                "--hour-angle-end-deg",
                "1.01",
                "--out",
                out,
            ],
            "too short",
        ),
        (
            vec![
                "--hour-angle-start-deg",
                "2",
                "--hour-angle-end-deg",
                "-2",
                "--out",
                out,
            ],
            "rising hour angle",
        ),
    ] {
        let o = stability(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} accepted");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.exists(), "{args:?} wrote {}", dir.display());
    }
}
