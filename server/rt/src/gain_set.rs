//! The gains an operator tunes live, as one plain value: what `SetGains` carries, what
//! the guard puts back, and what the API shows in force.

use feedtrack_control::aipid::AipidConfig;
use feedtrack_control::controller::{ControllerConfig, TuningError};
use feedtrack_control::executive::{ServoGains, ServoScaling};
use feedtrack_control::td::TdParams;

/// Everything an operator tunes live, as one plain value: the AIPID supervisor, the
/// paper predictor's two tracking differentiators and the drives' executive filters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainSet {
    /// The supervisor (per-leg initial gains, clamps, γ, on/off, …).
    pub supervisor: AipidConfig,
    /// The first differentiator (leg length; δ in m/s²).
    pub length_td: TdParams,
    /// The second differentiator (leg velocity; δ in m/s³).
    pub rate_td: TdParams,
    /// The six drives' executive filters (Table I units).
    pub executive: [ServoGains; 6],
}

impl GainSet {
    /// The gains of a controller configuration, with the executive filters `executive`.
    pub fn of(config: &ControllerConfig, executive: [ServoGains; 6]) -> Self {
        GainSet {
            supervisor: config.supervisor,
            length_td: config.paper_predictor.length_td,
            rate_td: config.paper_predictor.rate_td,
            executive,
        }
    }

    /// Table I with feed-forward matched to the assumed leg, for loops whose drives
    /// report no gains.
    pub fn table_i_executive() -> [ServoGains; 6] {
        std::array::from_fn(|i| ServoGains::table_i(i, &ServoScaling::default()))
    }

    /// Puts the supervisor and differentiators into `config` (for a run about to start).
    pub fn apply_to(&self, config: &mut ControllerConfig) {
        config.supervisor = self.supervisor;
        config.paper_predictor.length_td = self.length_td;
        config.paper_predictor.rate_td = self.rate_td;
    }

    /// Checks what the loop would refuse, so a bad set is refused before it is sent.
    pub fn validate(&self) -> Result<(), TuningError> {
        self.supervisor
            .validate()
            .map_err(TuningError::Supervisor)?;
        if self.length_td.h() != self.rate_td.h() {
            return Err(TuningError::Differentiator(
                feedtrack_control::td::TdError::StepMismatch(self.length_td.h(), self.rate_td.h()),
            ));
        }
        Ok(())
    }
}
