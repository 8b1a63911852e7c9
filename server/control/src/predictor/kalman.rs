//! A rival to the paper's predictor: the same suppositional 6-6 manipulator and the
//! same forward kinematics back to a pose, but each virtual leg estimated by a
//! constant-acceleration Kalman filter instead of two tracking differentiators.
//!
//! Why: Eq. 4 extrapolates from the *raw* measured length, so every prediction carries
//! the tracker's full noise; the differentiators filter only the derivatives, and their
//! estimates lag by 2·h0 − h. A Kalman filter on the model "jerk is white noise" gives
//! the least-squares estimate of length, velocity and acceleration together, filters
//! the length too, has no lag on a constant acceleration, and takes the real time
//! between samples, so dropped samples need no bridging.

use super::{PredictError, Predictor, check_sample};
use crate::hexapod::{HexapodGeometry, NewtonSettings};
use crate::predictor::suppositional_geometry;
use crate::{Legs, Pose};
use nalgebra::{Matrix3, RowVector3, Vector3};

/// Settings of [`KalmanPredictor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanPredictorConfig {
    /// The suppositional manipulator (as for the paper's predictor).
    pub geometry: HexapodGeometry,
    /// Standard deviation of a virtual leg length measurement, m.
    pub measurement_sigma_m: f64,
    /// Spectral density of the white jerk driving each virtual leg, m²/s⁵.
    pub jerk_density_m2_s5: f64,
    /// Forward-kinematics iteration settings.
    pub newton: NewtonSettings,
    /// A gap between samples longer than this (s) restarts the filters.
    pub max_gap_s: f64,
}

impl Default for KalmanPredictorConfig {
    /// The paper's suppositional manipulator; 30 µm per virtual leg (the tracker's
    /// ~60 µm lateral and 50 µrad angular noise projected on legs whose directions
    /// spread over the sphere); jerk density 0.01 m²/s⁵, about the jerk of a sway of a few
    /// millimetres at a fraction of a hertz; gaps up to 50 ms bridged.
    fn default() -> Self {
        KalmanPredictorConfig {
            geometry: suppositional_geometry(),
            measurement_sigma_m: 30e-6,
            jerk_density_m2_s5: 0.01,
            newton: NewtonSettings::default(),
            max_gap_s: 0.05,
        }
    }
}

/// One virtual leg's filter: state (length m, velocity m/s, acceleration m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
struct LegFilter {
    x: Vector3<f64>,
    p: Matrix3<f64>,
}

impl LegFilter {
    fn start(length: f64, sigma: f64) -> Self {
        // Velocity and acceleration unknown: start them wide so the first few samples
        // set them.
        LegFilter {
            x: Vector3::new(length, 0.0, 0.0),
            p: Matrix3::from_diagonal(&Vector3::new(sigma * sigma, 1e-2, 1.0)),
        }
    }

    fn step(&mut self, z: f64, dt: f64, r: f64, q: f64) {
        let f = Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        // Discretised white-jerk process noise.
        let (d2, d3, d4, d5) = (dt * dt, dt * dt * dt, dt.powi(4), dt.powi(5));
        let qm = Matrix3::new(
            d5 / 20.0,
            d4 / 8.0,
            d3 / 6.0,
            d4 / 8.0,
            d3 / 3.0,
            d2 / 2.0,
            d3 / 6.0,
            d2 / 2.0,
            dt,
        ) * q;
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + qm;
        let h = RowVector3::new(1.0, 0.0, 0.0);
        let s = self.p[(0, 0)] + r;
        let k = self.p.column(0) / s;
        self.x += k * (z - self.x[0]);
        self.p -= k * (h * self.p);
        // Keep P symmetric against rounding over millions of steps.
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

/// The Kalman-filter rival predictor.
#[derive(Debug, Clone)]
pub struct KalmanPredictor {
    config: KalmanPredictorConfig,
    filters: Option<[LegFilter; 6]>,
    last: Option<(f64, Pose)>,
}

impl KalmanPredictor {
    /// A predictor with no history.
    pub fn new(config: &KalmanPredictorConfig) -> Self {
        KalmanPredictor {
            config: *config,
            filters: None,
            last: None,
        }
    }
}

impl Predictor for KalmanPredictor {
    fn update(&mut self, t_s: f64, pose: &Pose) -> Result<(), PredictError> {
        check_sample(self.last_sample_time(), t_s, pose)?;
        let lengths = self.config.geometry.inverse(pose);
        let sigma = self.config.measurement_sigma_m;
        let gap = self.last.map(|(t, _)| t_s - t);
        match (&mut self.filters, gap) {
            (Some(filters), Some(dt)) if dt <= self.config.max_gap_s => {
                let r = sigma * sigma;
                for (f, &z) in filters.iter_mut().zip(lengths.iter()) {
                    f.step(z, dt, r, self.config.jerk_density_m2_s5);
                }
            }
            _ => {
                self.filters = Some(std::array::from_fn(|i| LegFilter::start(lengths[i], sigma)));
            }
        }
        self.last = Some((t_s, *pose));
        Ok(())
    }

    fn predict(&mut self, t_s: f64) -> Result<Pose, PredictError> {
        let (t_last, measured) = self.last.ok_or(PredictError::NoMeasurement)?;
        let filters = self.filters.as_ref().ok_or(PredictError::NoMeasurement)?;
        let tau = t_s - t_last;
        let predicted = Legs::from_fn(|i, _| {
            let x = &filters[i].x;
            x[0] + x[1] * tau + 0.5 * x[2] * tau * tau
        });
        let solution = self
            .config
            .geometry
            .forward(&predicted, &measured, &self.config.newton)?;
        Ok(solution.pose)
    }

    fn reset(&mut self) {
        self.filters = None;
        self.last = None;
    }

    fn last_sample_time(&self) -> Option<f64> {
        self.last.map(|(t, _)| t)
    }
}
