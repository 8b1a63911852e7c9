//! One telemetry sample per control tick, with the column names and units of
//! docs/TELEMETRY.md. Fields are SI; [`TelemetrySample::values`] converts to the column
//! units (degrees, millimetres, microseconds) in one place.

use crate::{Legs, Pose};

/// Number of telemetry columns.
pub const COLUMN_COUNT: usize = 95;

/// The column of the first pose's first component (`feed_des_x_m`).
const FIRST_POSE: usize = 5;
/// The column of the first leg vector's first component (`leg1_cmd_m`).
const FIRST_LEGS: usize = FIRST_POSE + 7 * 7;

/// The columns added to the first layout, in the order they were added: a stored row
/// of an older layout lacks the last of them (`recorder::codec` decodes it with those
/// unknown).
pub const ADDED_COLUMNS: [&str; 3] = ["utc", "ra_app_deg", "dec_app_deg"];

/// The pose prefixes, in column order.
pub const POSE_NAMES: [&str; 7] = [
    "feed_des",
    "feed_meas",
    "feed_true",
    "cabin_des",
    "cabin_meas",
    "cabin_pred",
    "cabin_true",
];

/// Column names, in order: the CSV header and the batch output's schema.
#[rustfmt::skip]
pub const COLUMNS: [&str; COLUMN_COUNT] = [
    "t_s", "utc", "hour_angle_deg", "ra_app_deg", "dec_app_deg",
    "feed_des_x_m", "feed_des_y_m", "feed_des_z_m", "feed_des_qw", "feed_des_qx", "feed_des_qy", "feed_des_qz",
    "feed_meas_x_m", "feed_meas_y_m", "feed_meas_z_m", "feed_meas_qw", "feed_meas_qx", "feed_meas_qy", "feed_meas_qz",
    "feed_true_x_m", "feed_true_y_m", "feed_true_z_m", "feed_true_qw", "feed_true_qx", "feed_true_qy", "feed_true_qz",
    "cabin_des_x_m", "cabin_des_y_m", "cabin_des_z_m", "cabin_des_qw", "cabin_des_qx", "cabin_des_qy", "cabin_des_qz",
    "cabin_meas_x_m", "cabin_meas_y_m", "cabin_meas_z_m", "cabin_meas_qw", "cabin_meas_qx", "cabin_meas_qy", "cabin_meas_qz",
    "cabin_pred_x_m", "cabin_pred_y_m", "cabin_pred_z_m", "cabin_pred_qw", "cabin_pred_qx", "cabin_pred_qy", "cabin_pred_qz",
    "cabin_true_x_m", "cabin_true_y_m", "cabin_true_z_m", "cabin_true_qw", "cabin_true_qx", "cabin_true_qy", "cabin_true_qz",
    "leg1_cmd_m", "leg2_cmd_m", "leg3_cmd_m", "leg4_cmd_m", "leg5_cmd_m", "leg6_cmd_m",
    "leg1_act_m", "leg2_act_m", "leg3_act_m", "leg4_act_m", "leg5_act_m", "leg6_act_m",
    "cable1_cmd_m", "cable2_cmd_m", "cable3_cmd_m", "cable4_cmd_m", "cable5_cmd_m", "cable6_cmd_m",
    "kp1", "kp2", "kp3", "kp4", "kp5", "kp6",
    "ki1", "ki2", "ki3", "ki4", "ki5", "ki6",
    "kd1", "kd2", "kd3", "kd4", "kd5", "kd6",
    "feed_meas_pos_err_mm", "feed_meas_point_err_deg", "cabin_meas_pos_err_mm", "cabin_meas_point_err_deg",
    "loop_late_us",
];

/// A pose that is not known (the simulator's truth on real hardware): every
/// component NaN, written as an empty CSV field.
pub fn unknown_pose() -> Pose {
    Pose::from_parts(
        nalgebra::Translation3::new(f64::NAN, f64::NAN, f64::NAN),
        nalgebra::Unit::new_unchecked(nalgebra::Quaternion::new(
            f64::NAN,
            f64::NAN,
            f64::NAN,
            f64::NAN,
        )),
    )
}

/// What one control tick did. Plain data, `Copy`, no heap: it crosses the lock-free
/// queue to the recorder and the live stream as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TelemetrySample {
    /// Time since the start of the run, s.
    pub t_s: f64,
    /// The UTC instant the tick stands for, Unix s: on the console the loop's clock when
    /// it ran, in a simulation the track's clock; NaN without a clock (a simulated
    /// hour-angle track). The column `utc` is its ISO 8601 text.
    pub utc_unix_s: f64,
    /// Hour angle pointed at (the source's, or an offset position's), rad.
    pub hour_angle_rad: f64,
    /// Apparent right ascension pointed at, CIO-based, rad; NaN without a clock
    /// ([`crate::trajectory::Track::pointed_place_at`]).
    pub ra_app_rad: f64,
    /// Apparent declination pointed at, rad.
    pub dec_app_rad: f64,
    /// Desired feed pose at this tick's time, global frame.
    pub feed_des: Pose,
    /// Measured feed pose: the cabin measurement composed with the Stewart forward
    /// kinematics of the leg feedback (how the paper measured it).
    pub feed_meas: Pose,
    /// The simulator's true feed pose; [`unknown_pose`] on hardware.
    pub feed_true: Pose,
    /// Desired cabin pose at this tick's time.
    pub cabin_des: Pose,
    /// The latest cabin measurement from the tracker.
    pub cabin_meas: Pose,
    /// The cabin pose predicted at this tick for one control period later.
    pub cabin_pred: Pose,
    /// The simulator's true cabin pose; [`unknown_pose`] on hardware.
    pub cabin_true: Pose,
    /// Leg length commands sent this tick, m.
    pub leg_cmd: Legs,
    /// Leg lengths measured this tick, m.
    pub leg_act: Legs,
    /// Unstretched cable length commands sent this tick, m.
    pub cable_cmd: Legs,
    /// Supervisor proportional gains per leg (dimensionless).
    pub kp: Legs,
    /// Supervisor integral gains per leg, 1/s.
    pub ki: Legs,
    /// Supervisor derivative gains per leg, s.
    pub kd: Legs,
    /// Distance between measured and desired feed position, m.
    pub feed_pos_err_m: f64,
    /// Angle between measured and desired feed axis, rad.
    pub feed_point_err_rad: f64,
    /// Distance between measured and desired cabin position, m.
    pub cabin_pos_err_m: f64,
    /// Angle between measured and desired cabin z-axis (the cabin's pitch error), rad.
    pub cabin_point_err_rad: f64,
    /// How late the tick started against its deadline, s (filled in by the loop).
    pub loop_late_s: f64,
}

fn put_pose(out: &mut [f64], p: &Pose) {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    out.copy_from_slice(&[t.x, t.y, t.z, q.w, q.i, q.j, q.k]);
}

impl TelemetrySample {
    /// The sample's values in the order and units of [`COLUMNS`].
    pub fn values(&self) -> [f64; COLUMN_COUNT] {
        let mut v = [0.0; COLUMN_COUNT];
        v[0] = self.t_s;
        v[1] = self.utc_unix_s;
        v[2] = self.hour_angle_rad.to_degrees();
        v[3] = self.ra_app_rad.to_degrees();
        v[4] = self.dec_app_rad.to_degrees();
        let poses = [
            &self.feed_des,
            &self.feed_meas,
            &self.feed_true,
            &self.cabin_des,
            &self.cabin_meas,
            &self.cabin_pred,
            &self.cabin_true,
        ];
        for (k, p) in poses.into_iter().enumerate() {
            put_pose(&mut v[FIRST_POSE + 7 * k..FIRST_POSE + 7 + 7 * k], p);
        }
        let vectors = [
            &self.leg_cmd,
            &self.leg_act,
            &self.cable_cmd,
            &self.kp,
            &self.ki,
            &self.kd,
        ];
        for (k, legs) in vectors.into_iter().enumerate() {
            v[FIRST_LEGS + 6 * k..FIRST_LEGS + 6 + 6 * k].copy_from_slice(legs.as_slice());
        }
        let e = FIRST_LEGS + 36;
        v[e] = self.feed_pos_err_m * 1e3;
        v[e + 1] = self.feed_point_err_rad.to_degrees();
        v[e + 2] = self.cabin_pos_err_m * 1e3;
        v[e + 3] = self.cabin_point_err_rad.to_degrees();
        v[e + 4] = self.loop_late_s * 1e6;
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_follow_the_design_pattern_and_are_unique() {
        let mut seen = std::collections::HashSet::new();
        for c in COLUMNS {
            assert!(seen.insert(c), "duplicate column {c}");
        }
        for (k, name) in POSE_NAMES.iter().enumerate() {
            let suffixes = ["_x_m", "_y_m", "_z_m", "_qw", "_qx", "_qy", "_qz"];
            for (j, s) in suffixes.iter().enumerate() {
                assert_eq!(COLUMNS[FIRST_POSE + 7 * k + j], format!("{name}{s}"));
            }
        }
        assert_eq!(COLUMNS[FIRST_LEGS], "leg1_cmd_m");
        assert_eq!(COLUMNS[FIRST_LEGS + 35], "kd6");
        assert_eq!(COLUMNS[COLUMN_COUNT - 1], "loop_late_us");
        assert_eq!(
            &COLUMNS[..5],
            ["t_s", "utc", "hour_angle_deg", "ra_app_deg", "dec_app_deg"]
        );
    }

    #[test]
    fn values_land_in_their_named_columns_with_column_units() {
        let pose = Pose::translation(1.0, 2.0, 3.0);
        let mut s = TelemetrySample {
            t_s: 4.0,
            utc_unix_s: 1.8e9,
            hour_angle_rad: 0.1,
            ra_app_rad: 0.3,
            dec_app_rad: -0.2,
            feed_des: pose,
            feed_meas: pose,
            feed_true: unknown_pose(),
            cabin_des: pose,
            cabin_meas: pose,
            cabin_pred: pose,
            cabin_true: pose,
            leg_cmd: Legs::repeat(0.7),
            leg_act: Legs::repeat(0.71),
            cable_cmd: Legs::repeat(20.0),
            kp: Legs::repeat(1.0),
            ki: Legs::repeat(2.0),
            kd: Legs::repeat(3.0),
            feed_pos_err_m: 0.002,
            feed_point_err_rad: 0.001,
            cabin_pos_err_m: 0.02,
            cabin_point_err_rad: 0.01,
            loop_late_s: 5e-6,
        };
        s.leg_cmd[5] = 0.75;
        let v = s.values();
        let col = |name: &str| v[COLUMNS.iter().position(|c| *c == name).unwrap()];
        assert!((col("hour_angle_deg") - 0.1f64.to_degrees()).abs() < 1e-12);
        assert_eq!(col("utc"), 1.8e9);
        assert!((col("ra_app_deg") - 0.3f64.to_degrees()).abs() < 1e-12);
        assert!((col("dec_app_deg") + 0.2f64.to_degrees()).abs() < 1e-12);
        assert_eq!(col("cabin_pred_y_m"), 2.0);
        assert_eq!(col("cabin_true_qw"), 1.0);
        assert!(col("feed_true_x_m").is_nan());
        assert_eq!(col("leg6_cmd_m"), 0.75);
        assert_eq!(col("cable3_cmd_m"), 20.0);
        assert_eq!(col("ki4"), 2.0);
        assert!((col("feed_meas_pos_err_mm") - 2.0).abs() < 1e-12);
        assert!((col("loop_late_us") - 5.0).abs() < 1e-9);
    }
}
