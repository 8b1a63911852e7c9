//! `[gain_guard]`: how a live gain change is watched and rolled back
//! (`rt::guard`). Optional: without the section the defaults hold.

use super::keys::{Checker, Keys, Rule, section};

section! {
    /// `[gain_guard]`; a missing key takes its default.
    #[serde(default)]
    pub struct GainGuardSection {
        pub enabled: bool => Any,
        pub window_s: f64 => Positive,
        pub averaging_s: f64 => Positive,
        pub error_rms_mm: f64 => Positive,
        pub oscillation_rms_mm: f64 => Positive,
        /// Below the loop's Nyquist frequency, `control.rate_hz / 2`.
        pub oscillation_cutoff_hz: f64 => Positive,
    }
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
        self.check_keys("gain_guard", Rule::Any, p);
        // The high-pass must sit below the loop's Nyquist frequency to mean anything.
        let cutoff = self.oscillation_cutoff_hz;
        if cutoff.is_finite() && cutoff > 0.0 && cutoff > rate_hz / 2.0 {
            p.push(
                "gain_guard.oscillation_cutoff_hz",
                format!(
                    "must not exceed control.rate_hz / 2 = {} Hz, is {cutoff}",
                    rate_hz / 2.0
                ),
            );
        }
    }
}

/// How a gain change is watched (profile `[gain_guard]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardConfig {
    /// Whether changes are watched at all.
    pub enabled: bool,
    /// How long after a change the legs are watched, s.
    pub window_s: f64,
    /// Time constant of both RMS, s.
    pub averaging_s: f64,
    /// Largest tolerated RMS tracking error of any leg, m.
    pub error_rms_m: f64,
    /// Largest tolerated RMS of any leg's error above the cutoff, m.
    pub oscillation_rms_m: f64,
    /// Cutoff of the oscillation measure's high-pass, Hz.
    pub oscillation_cutoff_hz: f64,
}

impl Default for GuardConfig {
    /// 5 s window, 0.25 s averaging, 0.5 mm tracking RMS, 0.1 mm oscillation RMS above
    /// 5 Hz: `docs/ALARMS.md` gives the measurements behind them.
    fn default() -> Self {
        GuardConfig {
            enabled: true,
            window_s: 5.0,
            averaging_s: 0.25,
            error_rms_m: 0.5e-3,
            oscillation_rms_m: 0.1e-3,
            oscillation_cutoff_hz: 5.0,
        }
    }
}
