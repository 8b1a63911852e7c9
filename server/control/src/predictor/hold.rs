//! No prediction: the latest measurement stands for the future pose. The reference
//! that shows what prediction buys.

use super::{PredictError, Predictor, check_sample};
use crate::Pose;

/// Returns the latest measured pose for any time.
#[derive(Debug, Clone, Default)]
pub struct HoldPredictor {
    last: Option<(f64, Pose)>,
}

impl HoldPredictor {
    /// A predictor with no measurement yet.
    pub fn new() -> Self {
        HoldPredictor::default()
    }
}

impl Predictor for HoldPredictor {
    fn update(&mut self, t_s: f64, pose: &Pose) -> Result<(), PredictError> {
        check_sample(self.last_sample_time(), t_s, pose)?;
        self.last = Some((t_s, *pose));
        Ok(())
    }

    fn predict(&mut self, _t_s: f64) -> Result<Pose, PredictError> {
        self.last.map(|(_, p)| p).ok_or(PredictError::NoMeasurement)
    }

    fn reset(&mut self) {
        self.last = None;
    }

    fn last_sample_time(&self) -> Option<f64> {
        self.last.map(|(t, _)| t)
    }
}
