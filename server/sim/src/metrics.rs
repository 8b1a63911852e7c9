//! Error metrics of a run, accumulated tick by tick so a 15-minute run at 1 kHz needs
//! no stored telemetry to be summarised.

use feedtrack_control::Pose;
use feedtrack_control::frames::axis_angle_between;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// RMS and maximum of one error channel. A channel without one finite sample has NaN
/// for both, which JSON carries as `null`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct Stat {
    /// Root mean square.
    #[schema(value_type = Option<f64>, required = true)]
    pub rms: f64,
    /// Largest absolute value.
    #[schema(value_type = Option<f64>, required = true)]
    pub max: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Accumulator {
    sum_sq: f64,
    max: f64,
    n: u64,
}

impl Accumulator {
    fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.sum_sq += v * v;
            self.max = self.max.max(v.abs());
            self.n += 1;
        }
    }
    fn stat(&self) -> Stat {
        if self.n == 0 {
            return Stat {
                rms: f64::NAN,
                max: f64::NAN,
            };
        }
        Stat {
            rms: (self.sum_sq / self.n as f64).sqrt(),
            max: self.max,
        }
    }
}

/// Summary metrics of a run. Millimetres and degrees, as in the report.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct Metrics {
    /// True feed position error (simulator truth against the desired pose), mm.
    pub feed_true_pos_err_mm: Stat,
    /// True feed pointing error, deg.
    pub feed_true_point_err_deg: Stat,
    /// Feed position error as the paper measured it (cabin measurement ∘ leg forward
    /// kinematics), mm.
    pub feed_meas_pos_err_mm: Stat,
    /// Feed pointing error as the paper measured it, deg.
    pub feed_meas_point_err_deg: Stat,
    /// True feed error along X, Y, Z, mm.
    pub feed_true_err_xyz_mm: [Stat; 3],
    /// True cabin position error, mm.
    pub cabin_true_pos_err_mm: Stat,
    /// True cabin pointing (pitch) error, deg.
    pub cabin_true_point_err_deg: Stat,
    /// True cabin error along X, Y, Z, mm.
    pub cabin_true_err_xyz_mm: [Stat; 3],
    /// Error of the cabin prediction made one tick earlier against the true cabin now,
    /// position of the cabin-frame origin, mm.
    pub prediction_pos_err_mm: Stat,
    /// Error of that prediction in orientation, deg.
    pub prediction_angle_err_deg: Stat,
}

/// Accumulates [`Metrics`].
#[derive(Debug, Clone, Default)]
pub struct MetricsAccumulator {
    feed_pos: Accumulator,
    feed_point: Accumulator,
    feed_meas_pos: Accumulator,
    feed_meas_point: Accumulator,
    feed_xyz: [Accumulator; 3],
    cabin_pos: Accumulator,
    cabin_point: Accumulator,
    cabin_xyz: [Accumulator; 3],
    pred_pos: Accumulator,
    pred_angle: Accumulator,
}

/// One tick's poses, as the metrics need them.
pub struct TickPoses<'a> {
    /// Desired feed pose.
    pub feed_des: &'a Pose,
    /// True feed pose.
    pub feed_true: &'a Pose,
    /// Feed pose as measured.
    pub feed_meas: &'a Pose,
    /// Desired cabin pose.
    pub cabin_des: &'a Pose,
    /// True cabin pose.
    pub cabin_true: &'a Pose,
    /// The prediction for this tick made at the previous one, if any.
    pub previous_prediction: Option<&'a Pose>,
}

impl MetricsAccumulator {
    /// Adds one tick.
    pub fn add(&mut self, p: &TickPoses<'_>) {
        let feed = p.feed_true.translation.vector - p.feed_des.translation.vector;
        self.feed_pos.add(feed.norm() * 1e3);
        self.feed_point
            .add(axis_angle_between(p.feed_true, p.feed_des).to_degrees());
        let meas = p.feed_meas.translation.vector - p.feed_des.translation.vector;
        self.feed_meas_pos.add(meas.norm() * 1e3);
        self.feed_meas_point
            .add(axis_angle_between(p.feed_meas, p.feed_des).to_degrees());
        let cabin = p.cabin_true.translation.vector - p.cabin_des.translation.vector;
        self.cabin_pos.add(cabin.norm() * 1e3);
        self.cabin_point
            .add(axis_angle_between(p.cabin_true, p.cabin_des).to_degrees());
        for i in 0..3 {
            self.feed_xyz[i].add(feed[i] * 1e3);
            self.cabin_xyz[i].add(cabin[i] * 1e3);
        }
        if let Some(pred) = p.previous_prediction {
            let d = pred.translation.vector - p.cabin_true.translation.vector;
            self.pred_pos.add(d.norm() * 1e3);
            self.pred_angle
                .add(pred.rotation.angle_to(&p.cabin_true.rotation).to_degrees());
        }
    }

    /// The metrics so far.
    pub fn metrics(&self) -> Metrics {
        Metrics {
            feed_true_pos_err_mm: self.feed_pos.stat(),
            feed_true_point_err_deg: self.feed_point.stat(),
            feed_meas_pos_err_mm: self.feed_meas_pos.stat(),
            feed_meas_point_err_deg: self.feed_meas_point.stat(),
            feed_true_err_xyz_mm: self.feed_xyz.map(|a| a.stat()),
            cabin_true_pos_err_mm: self.cabin_pos.stat(),
            cabin_true_point_err_deg: self.cabin_point.stat(),
            cabin_true_err_xyz_mm: self.cabin_xyz.map(|a| a.stat()),
            prediction_pos_err_mm: self.pred_pos.stat(),
            prediction_angle_err_deg: self.pred_angle.stat(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_and_max_of_known_values() {
        let mut a = Accumulator::default();
        for v in [3.0, -4.0, f64::NAN] {
            a.add(v);
        }
        let s = a.stat();
        assert!((s.rms - (12.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(s.max, 4.0);
    }
}
