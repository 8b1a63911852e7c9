//! `[gain_guard]`: how a live gain change is watched and rolled back
//! (`rt::guard`). Optional: without the section the defaults hold.

use serde::{Deserialize, Serialize};

use super::Checker;
use crate::rt::guard::GuardConfig;

/// `[gain_guard]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GainGuardSection {
    pub enabled: bool,
    pub window_s: f64,
    pub averaging_s: f64,
    pub error_rms_mm: f64,
    pub oscillation_rms_mm: f64,
    pub oscillation_cutoff_hz: f64,
}

impl Default for GainGuardSection {
    fn default() -> Self {
        let d = GuardConfig::default();
        GainGuardSection {
            enabled: d.enabled,
            window_s: d.window_s,
            averaging_s: d.averaging_s,
            error_rms_mm: d.error_rms_m * 1e3,
            oscillation_rms_mm: d.oscillation_rms_m * 1e3,
            oscillation_cutoff_hz: d.oscillation_cutoff_hz,
        }
    }
}

impl GainGuardSection {
    /// In SI, for the loop.
    pub fn config(&self) -> GuardConfig {
        GuardConfig {
            enabled: self.enabled,
            window_s: self.window_s,
            averaging_s: self.averaging_s,
            error_rms_m: self.error_rms_mm * 1e-3,
            oscillation_rms_m: self.oscillation_rms_mm * 1e-3,
            oscillation_cutoff_hz: self.oscillation_cutoff_hz,
        }
    }

    pub(super) fn check(&self, p: &mut Checker, rate_hz: f64) {
        p.positive("gain_guard.window_s", self.window_s);
        p.positive("gain_guard.averaging_s", self.averaging_s);
        p.positive("gain_guard.error_rms_mm", self.error_rms_mm);
        p.positive("gain_guard.oscillation_rms_mm", self.oscillation_rms_mm);
        // The high-pass must sit below the loop's Nyquist frequency to mean anything.
        p.range(
            "gain_guard.oscillation_cutoff_hz",
            self.oscillation_cutoff_hz,
            f64::MIN_POSITIVE,
            rate_hz / 2.0,
        );
    }
}
