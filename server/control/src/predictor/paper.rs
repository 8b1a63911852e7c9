//! The paper's predictor (§3): the cabin is the moving platform of a suppositional 6-6
//! parallel manipulator. Each measured pose gives six virtual leg lengths by inverse
//! kinematics; each length goes through two serial Han tracking differentiators
//! (velocity, then acceleration); Eq. 4 extrapolates every length over the horizon;
//! forward kinematics turns the six predicted lengths back into a pose. Predicting in
//! the decoupled joint space keeps the coupling between the cabin's degrees of freedom
//! that a per-axis extrapolation loses.

use nalgebra::Vector3;

use super::{PredictError, Predictor, check_sample};
use crate::hexapod::{HexapodGeometry, NewtonSettings};
use crate::td::{Derivatives, SerialTd, TdParams};
use crate::{Legs, Pose};

/// The default suppositional manipulator: base joints on a 25 m ring about the dish
/// axis at the tower-top height of 31.36 m (three pairs 87° apart), cabin joints on the
/// cabin's 0.5 m rim (pairs 31° apart), crossed legs. Its Jacobian condition number,
/// rotations scaled by 0.5 m, stays between 2.58 and 2.65 along the paper's track. The
/// manipulator exists only in the computation, so its size is chosen for conditioning,
/// not for building.
pub fn suppositional_geometry() -> HexapodGeometry {
    let mut g =
        HexapodGeometry::crossed_pairs(25.0, 0.0, 87f64.to_radians(), 0.5, 31f64.to_radians());
    for b in &mut g.base {
        *b += Vector3::new(0.0, 0.0, 31.36);
    }
    g
}

/// Settings of [`PaperPredictor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperPredictorConfig {
    /// The suppositional manipulator: base joints in the global frame, platform joints
    /// in the cabin frame, m.
    pub geometry: HexapodGeometry,
    /// The first differentiator of each leg (on the length, m). Its step h is the
    /// tracker's sample period.
    pub length_td: TdParams,
    /// The second differentiator of each leg (on the leg velocity, m/s).
    pub rate_td: TdParams,
    /// Forward-kinematics iteration settings.
    pub newton: NewtonSettings,
    /// A gap between samples longer than this (s) restarts the differentiators; shorter
    /// gaps are bridged by stepping through the missed samples.
    pub max_gap_s: f64,
}

impl Default for PaperPredictorConfig {
    /// The default geometry and the 330 Hz leg differentiators of
    /// [`TdParams::cabin_leg`] and [`TdParams::cabin_leg_rate`]; gaps up to 50 ms are
    /// bridged.
    fn default() -> Self {
        PaperPredictorConfig {
            geometry: suppositional_geometry(),
            length_td: TdParams::cabin_leg(),
            rate_td: TdParams::cabin_leg_rate(),
            newton: NewtonSettings::default(),
            max_gap_s: 0.05,
        }
    }
}

/// The paper's tracking-differentiator predictor.
#[derive(Debug, Clone)]
pub struct PaperPredictor {
    config: PaperPredictorConfig,
    tds: [SerialTd; 6],
    estimates: [Derivatives; 6],
    /// Latest sample: time (s), measured virtual leg lengths (m), measured pose.
    last: Option<(f64, Legs, Pose)>,
}

impl PaperPredictor {
    /// A predictor with no history.
    ///
    /// # Panics
    /// When the two differentiators have different steps; profile validation refuses
    /// such a configuration before it gets here.
    pub fn new(config: &PaperPredictorConfig) -> Self {
        let td = SerialTd::new(config.length_td, config.rate_td)
            .expect("the two differentiators of a leg share one step");
        PaperPredictor {
            config: *config,
            tds: [td; 6],
            estimates: [Derivatives::default(); 6],
            last: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &PaperPredictorConfig {
        &self.config
    }

    /// Changes the two differentiators of every virtual leg, keeping their state (see
    /// [`SerialTd::set_params`]); on an error nothing changes.
    pub fn set_differentiators(
        &mut self,
        length_td: TdParams,
        rate_td: TdParams,
    ) -> Result<(), crate::td::TdError> {
        let mut tds = self.tds;
        for td in &mut tds {
            td.set_params(length_td, rate_td)?;
        }
        self.tds = tds;
        self.config.length_td = length_td;
        self.config.rate_td = rate_td;
        Ok(())
    }

    /// The virtual leg lengths (m) of the suppositional manipulator at cabin `pose`.
    pub fn virtual_legs(&self, pose: &Pose) -> Legs {
        self.config.geometry.inverse(pose)
    }

    /// The differentiators' latest estimates of every virtual leg: value (m), velocity
    /// (m/s), acceleration (m/s²).
    pub fn estimates(&self) -> &[Derivatives; 6] {
        &self.estimates
    }

    fn feed(&mut self, lengths: &Legs) -> Result<(), PredictError> {
        for i in 0..6 {
            self.estimates[i] = self.tds[i]
                .update(lengths[i])
                .map_err(|_| PredictError::BadSample)?;
        }
        Ok(())
    }
}

impl Predictor for PaperPredictor {
    fn update(&mut self, t_s: f64, pose: &Pose) -> Result<(), PredictError> {
        check_sample(self.last_sample_time(), t_s, pose)?;
        let lengths = self.virtual_legs(pose);
        let h = self.config.length_td.h();
        if let Some((t_prev, prev, _)) = self.last {
            let gap = t_s - t_prev;
            if gap > self.config.max_gap_s {
                self.tds.iter_mut().for_each(SerialTd::reset);
            } else {
                // Bridge dropped samples by feeding the straight line between the two
                // we have, so the differentiators keep their fixed step.
                let steps = (gap / h).round().max(1.0) as u32;
                for k in 1..steps {
                    let f = k as f64 / steps as f64;
                    self.feed(&(prev + (lengths - prev) * f))?;
                }
            }
        }
        self.feed(&lengths)?;
        self.last = Some((t_s, lengths, *pose));
        Ok(())
    }

    fn predict(&mut self, t_s: f64) -> Result<Pose, PredictError> {
        let (t_last, lengths, measured) = self.last.ok_or(PredictError::NoMeasurement)?;
        let tau = t_s - t_last;
        // Eq. 4 on each virtual leg: L̃ = L + v·τ + ½·a·τ², from the measured length
        // and the differentiators' velocity and acceleration.
        let predicted = Legs::from_fn(|i, _| {
            let e = &self.estimates[i];
            lengths[i] + e.velocity * tau + 0.5 * e.acceleration * tau * tau
        });
        // The measurement is millimetres from the answer: a warm start that needs two
        // or three Newton steps and has no history that could go stale.
        let solution = self
            .config
            .geometry
            .forward(&predicted, &measured, &self.config.newton)?;
        Ok(solution.pose)
    }

    fn reset(&mut self) {
        self.tds.iter_mut().for_each(SerialTd::reset);
        self.estimates = [Derivatives::default(); 6];
        self.last = None;
    }

    fn last_sample_time(&self) -> Option<f64> {
        self.last.map(|(t, _, _)| t)
    }
}
