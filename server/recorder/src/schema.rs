//! The quantisation step of every telemetry column, chosen well below what the
//! instrument behind it resolves, so that storing a channel on its grid loses nothing
//! an engineer could measure. Steps are powers of ten of the column's unit (the units
//! of `telemetry::COLUMNS`), which keeps the decoded values short in the CSV.
//!
//! | columns | step | instrument resolution it is compared with |
//! | --- | --- | --- |
//! | `t_s` | 1 ns | tick times are whole multiples of the period |
//! | `utc` (Unix s) | 1 µs | the CSV's ISO text and the Parquet timestamp hold microseconds; the loop's lateness is read in µs |
//! | `hour_angle_deg`, `ra_app_deg`, `dec_app_deg` | 1e-9 deg | 0.3 nm of feed travel on the 18.8 m focal sphere |
//! | pose positions `*_x_m`, `*_y_m`, `*_z_m` | 0.1 µm | tracker noise 61 µm; leg encoder 0.61 µm through the feed's forward kinematics |
//! | pose quaternion components `*_qw` … `*_qz` | 1e-9 | tracker 50 µrad; a component step of 1e-9 is ~2 nrad |
//! | `leg*_cmd_m`, `leg*_act_m` | 0.01 µm | leg encoder 0.61 µm per count |
//! | `cable*_cmd_m` | 0.01 µm | winch encoder 2.09 µm per count |
//! | `kp*`, `ki*`, `kd*` | 1e-6 of the gain's unit | gains are set by people to 3–4 digits |
//! | `feed_meas_pos_err_mm`, `cabin_meas_pos_err_mm` | 1e-5 mm (10 nm) | derived from the positions above |
//! | `feed_meas_point_err_deg`, `cabin_meas_point_err_deg` | 1e-7 deg (1.7 nrad) | tracker 50 µrad |
//! | `loop_late_us` | 1e-3 µs (1 ns) | the loop's clock reads in ns |

use feedtrack_control::telemetry::{COLUMN_COUNT, COLUMNS};

/// Decimal exponent of the quantisation step of a column: the step is
/// `10^-decimals(column)` in the column's unit.
pub fn decimals(column: usize) -> i8 {
    let name = COLUMNS[column];
    let quaternion = ["_qw", "_qx", "_qy", "_qz"]
        .iter()
        .any(|s| name.ends_with(s));
    if name == "utc" {
        6
    } else if name == "t_s"
        || name == "hour_angle_deg"
        || name == "ra_app_deg"
        || name == "dec_app_deg"
        || quaternion
    {
        9
    } else if name.starts_with("leg") || name.starts_with("cable") {
        8
    } else if name.ends_with("_m") || name.ends_with("_deg") {
        7
    } else if name.starts_with('k') {
        6
    } else if name.ends_with("_mm") {
        5
    } else if name == "loop_late_us" {
        3
    } else {
        // A column added later without a step of its own: fine enough to lose nothing
        // measurable until someone chooses its step.
        9
    }
}

/// The quantisation step of every column, in column units.
pub fn steps() -> [f64; COLUMN_COUNT] {
    std::array::from_fn(|c| 10f64.powi(-i32::from(decimals(c))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_has_the_documented_step() {
        let step = |name: &str| steps()[COLUMNS.iter().position(|c| *c == name).unwrap()];
        assert_eq!(step("t_s"), 1e-9);
        assert_eq!(step("feed_meas_x_m"), 1e-7);
        assert_eq!(step("cabin_true_qz"), 1e-9);
        assert_eq!(step("leg3_act_m"), 1e-8);
        assert_eq!(step("cable6_cmd_m"), 1e-8);
        assert_eq!(step("kd2"), 1e-6);
        assert_eq!(step("feed_meas_pos_err_mm"), 1e-5);
        assert_eq!(step("cabin_meas_point_err_deg"), 1e-7);
        assert_eq!(step("loop_late_us"), 1e-3);
        assert_eq!(step("hour_angle_deg"), 1e-9);
        assert_eq!(step("ra_app_deg"), 1e-9);
        assert_eq!(step("dec_app_deg"), 1e-9);
        assert_eq!(step("utc"), 1e-6);
    }
}
