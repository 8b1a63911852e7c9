//! The chunk codec on real simulated telemetry: every channel back within half its
//! quantisation step, unknown values unknown, and the 200-bytes-per-tick budget.

use crate::common::{as_hardware, assert_within_steps, paper_track};
use feedtrack_control::telemetry::COLUMNS;
use feedtrack_recorder::codec::{Row, decode, encode};

/// Bytes per tick of `rows` stored in one-second chunks.
fn bytes_per_tick(rows: &[Row]) -> f64 {
    let bytes: usize = rows.chunks(1000).map(|c| encode(c).len()).sum();
    bytes as f64 / rows.len() as f64
}

#[test]
fn simulated_paper_track_round_trips_within_half_a_step_and_fits_the_budget() {
    let samples = paper_track(10.0);
    let rows: Vec<Row> = samples.iter().map(|s| s.values()).collect();
    for chunk in rows.chunks(1000) {
        assert_within_steps(chunk, &decode(&encode(chunk)).unwrap());
    }
    let per_tick = bytes_per_tick(&rows);
    println!("simulated paper track, with truth: {per_tick:.1} bytes per tick");
    assert!(per_tick <= 200.0, "{per_tick:.1} bytes per tick");
}

#[test]
fn hardware_telemetry_keeps_its_unknown_truth_unknown() {
    let samples = as_hardware(&paper_track(3.0));
    let rows: Vec<Row> = samples.iter().map(|s| s.values()).collect();
    let back: Vec<Row> = rows
        .chunks(1000)
        .flat_map(|c| decode(&encode(c)).unwrap())
        .collect();
    assert_within_steps(&rows, &back);
    let at = |name: &str| COLUMNS.iter().position(|c| *c == name).unwrap();
    let (truth, measured) = (at("feed_true_x_m"), at("feed_meas_x_m"));
    assert!(
        back.iter()
            .all(|r| r[truth..truth + 7].iter().all(|v| v.is_nan()))
    );
    assert!(
        back.iter()
            .all(|r| r[measured..measured + 7].iter().all(|v| v.is_finite()))
    );
    let per_tick = bytes_per_tick(&rows);
    println!("simulated paper track, hardware columns: {per_tick:.1} bytes per tick");
    assert!(per_tick <= 200.0, "{per_tick:.1} bytes per tick");
}

#[test]
fn gaps_in_a_channel_come_back_as_gaps() {
    let mut rows: Vec<Row> = paper_track(1.0).iter().map(|s| s.values()).collect();
    // A tracker drop-out: the cabin measurement unknown for a stretch.
    for r in &mut rows[200..260] {
        r[30..37].fill(f64::NAN);
    }
    let back = decode(&encode(&rows)).unwrap();
    assert_within_steps(&rows, &back);
    assert!(back[230][30].is_nan() && back[199][30].is_finite() && back[260][30].is_finite());
}
