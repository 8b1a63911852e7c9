//! Cabin predictors: from timestamped cabin measurements, the cabin pose at a later
//! time (paper §3). One file per predictor, all behind [`Predictor`]; the controller
//! holds a [`CabinPredictor`] chosen by [`PredictorKind`].
//!
//! To add a predictor: write `predictor/<name>.rs` with a type implementing
//! [`Predictor`], add a variant to [`PredictorKind`] and [`CabinPredictor`], forward
//! the four trait methods in `CabinPredictor`'s impl, and name it in the profile
//! parser and the API's predictor names.

mod finite_difference;
mod hold;
mod kalman;
mod paper;

pub use finite_difference::FiniteDifferencePredictor;
pub use hold::HoldPredictor;
pub use kalman::{KalmanPredictor, KalmanPredictorConfig};
pub use paper::{PaperPredictor, PaperPredictorConfig, suppositional_geometry};

use crate::Pose;
use crate::hexapod::KinematicsError;

/// Why a predictor could not answer.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PredictError {
    /// No measurement has been given yet.
    #[error("no cabin measurement yet")]
    NoMeasurement,
    /// A measurement was not newer than the previous one, or was non-finite.
    #[error("cabin measurement out of order or non-finite")]
    BadSample,
    /// The forward kinematics of the suppositional manipulator failed.
    #[error("prediction forward kinematics failed: {0}")]
    Kinematics(#[from] KinematicsError),
}

/// A cabin predictor. Implementations are allocation-free after construction.
pub trait Predictor {
    /// Takes a new cabin measurement `pose` (cabin frame → global) taken at `t_s`
    /// (seconds, any fixed origin, strictly increasing).
    fn update(&mut self, t_s: f64, pose: &Pose) -> Result<(), PredictError>;
    /// The predicted cabin pose at `t_s` (normally the last sample time plus the
    /// latency and one control period).
    fn predict(&mut self, t_s: f64) -> Result<Pose, PredictError>;
    /// Forgets all history (after a tracker drop-out or a mode change).
    fn reset(&mut self);
    /// The time of the latest measurement taken, s, if any.
    fn last_sample_time(&self) -> Option<f64>;
}

/// Which predictor the controller runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PredictorKind {
    /// The paper's: suppositional 6-6 manipulator, Han differentiators, FK (§3).
    Paper,
    /// The paper's baseline: per-degree-of-freedom finite differences with uniform
    /// acceleration.
    FiniteDifference,
    /// No prediction: the latest measurement is used as it is.
    None,
    /// A rival: the paper's suppositional manipulator with a constant-acceleration
    /// Kalman filter per virtual leg instead of the differentiators.
    Kalman,
}

impl PredictorKind {
    /// The name used in profiles, the API and reports.
    pub fn name(self) -> &'static str {
        match self {
            PredictorKind::Paper => "paper",
            PredictorKind::FiniteDifference => "finite-difference",
            PredictorKind::None => "none",
            PredictorKind::Kalman => "kalman",
        }
    }

    /// Parses a name written by [`PredictorKind::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        [
            PredictorKind::Paper,
            PredictorKind::FiniteDifference,
            PredictorKind::None,
            PredictorKind::Kalman,
        ]
        .into_iter()
        .find(|k| k.name() == name)
    }
}

/// One of the predictors, chosen at run time without a heap allocation.
// The paper's predictor is ~1.2 kB against ~0.2 kB for the others; one lives per
// controller, built once, so the size is worth not having a heap pointer in the tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum CabinPredictor {
    /// See [`PaperPredictor`].
    Paper(PaperPredictor),
    /// See [`FiniteDifferencePredictor`].
    FiniteDifference(FiniteDifferencePredictor),
    /// See [`HoldPredictor`].
    None(HoldPredictor),
    /// See [`KalmanPredictor`].
    Kalman(KalmanPredictor),
}

impl CabinPredictor {
    /// Builds the predictor of `kind`; `paper` configures the paper's, `kalman` the
    /// rival.
    pub fn new(
        kind: PredictorKind,
        paper: &PaperPredictorConfig,
        kalman: &KalmanPredictorConfig,
    ) -> Self {
        match kind {
            PredictorKind::Paper => CabinPredictor::Paper(PaperPredictor::new(paper)),
            PredictorKind::FiniteDifference => {
                CabinPredictor::FiniteDifference(FiniteDifferencePredictor::new())
            }
            PredictorKind::None => CabinPredictor::None(HoldPredictor::new()),
            PredictorKind::Kalman => CabinPredictor::Kalman(KalmanPredictor::new(kalman)),
        }
    }

    /// Which predictor this is.
    pub fn kind(&self) -> PredictorKind {
        match self {
            CabinPredictor::Paper(_) => PredictorKind::Paper,
            CabinPredictor::FiniteDifference(_) => PredictorKind::FiniteDifference,
            CabinPredictor::None(_) => PredictorKind::None,
            CabinPredictor::Kalman(_) => PredictorKind::Kalman,
        }
    }

    /// Changes the paper predictor's differentiators, keeping their state; the other
    /// predictors have none and ignore it. On an error nothing changes.
    pub fn set_differentiators(
        &mut self,
        length_td: crate::td::TdParams,
        rate_td: crate::td::TdParams,
    ) -> Result<(), crate::td::TdError> {
        match self {
            CabinPredictor::Paper(p) => p.set_differentiators(length_td, rate_td),
            _ => Ok(()),
        }
    }

    fn inner(&mut self) -> &mut dyn Predictor {
        match self {
            CabinPredictor::Paper(p) => p,
            CabinPredictor::FiniteDifference(p) => p,
            CabinPredictor::None(p) => p,
            CabinPredictor::Kalman(p) => p,
        }
    }
}

impl Predictor for CabinPredictor {
    fn update(&mut self, t_s: f64, pose: &Pose) -> Result<(), PredictError> {
        self.inner().update(t_s, pose)
    }
    fn predict(&mut self, t_s: f64) -> Result<Pose, PredictError> {
        self.inner().predict(t_s)
    }
    fn reset(&mut self) {
        self.inner().reset()
    }
    fn last_sample_time(&self) -> Option<f64> {
        match self {
            CabinPredictor::Paper(p) => p.last_sample_time(),
            CabinPredictor::FiniteDifference(p) => p.last_sample_time(),
            CabinPredictor::None(p) => p.last_sample_time(),
            CabinPredictor::Kalman(p) => p.last_sample_time(),
        }
    }
}

/// Checks that a sample is finite and newer than `last`.
fn check_sample(last: Option<f64>, t_s: f64, pose: &Pose) -> Result<(), PredictError> {
    let finite = t_s.is_finite()
        && pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite());
    match last {
        _ if !finite => Err(PredictError::BadSample),
        Some(prev) if t_s <= prev => Err(PredictError::BadSample),
        _ => Ok(()),
    }
}
