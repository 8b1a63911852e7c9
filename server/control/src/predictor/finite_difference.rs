//! The paper's baseline predictor (§3, "the conventional algorithm"): each of the six
//! degrees of freedom (x, y, z and roll, pitch, yaw) on its own, velocity and
//! acceleration by backward differences, uniformly accelerated motion over the horizon.

use nalgebra::{Translation3, UnitQuaternion, Vector6};

use super::{PredictError, Predictor, check_sample};
use crate::Pose;

/// Per-degree-of-freedom finite-difference predictor.
#[derive(Debug, Clone, Default)]
pub struct FiniteDifferencePredictor {
    /// Latest sample time, s, and its six coordinates (m, rad).
    last: Option<(f64, Vector6<f64>)>,
    /// Latest velocity, m/s and rad/s, once two samples were seen.
    velocity: Option<Vector6<f64>>,
    /// Latest acceleration, m/s² and rad/s², once three samples were seen.
    acceleration: Vector6<f64>,
}

/// Position and roll–pitch–yaw (R = Rz(yaw)·Ry(pitch)·Rx(roll)) of a pose.
fn coordinates(pose: &Pose) -> Vector6<f64> {
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    Vector6::new(t.x, t.y, t.z, roll, pitch, yaw)
}

fn wrap_angle(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

impl FiniteDifferencePredictor {
    /// A predictor with no history.
    pub fn new() -> Self {
        FiniteDifferencePredictor::default()
    }
}

impl Predictor for FiniteDifferencePredictor {
    fn update(&mut self, t_s: f64, pose: &Pose) -> Result<(), PredictError> {
        check_sample(self.last_sample_time(), t_s, pose)?;
        let x = coordinates(pose);
        if let Some((t_prev, x_prev)) = self.last {
            let h = t_s - t_prev;
            let mut dx = x - x_prev;
            for k in 3..6 {
                dx[k] = wrap_angle(dx[k]);
            }
            let v = dx / h;
            if let Some(v_prev) = self.velocity {
                self.acceleration = (v - v_prev) / h;
            }
            self.velocity = Some(v);
        }
        self.last = Some((t_s, x));
        Ok(())
    }

    fn predict(&mut self, t_s: f64) -> Result<Pose, PredictError> {
        let (t_last, x) = self.last.ok_or(PredictError::NoMeasurement)?;
        let tau = t_s - t_last;
        let v = self.velocity.unwrap_or_else(Vector6::zeros);
        let p = x + v * tau + self.acceleration * (0.5 * tau * tau);
        Ok(Pose::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_euler_angles(p[3], p[4], p[5]),
        ))
    }

    fn reset(&mut self) {
        *self = FiniteDifferencePredictor::default();
    }

    fn last_sample_time(&self) -> Option<f64> {
        self.last.map(|(t, _)| t)
    }
}
