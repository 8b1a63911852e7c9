//! What an operator tunes live, as the API writes it: the body of `PUT /gains` (and of
//! `GET /gains` beside the adapted gains), checked by the profile's own rules, and the
//! gains that events carry.

use feedtrack_control::aipid::Gains;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use feedtrack_rt::GainSet;

/// One set of AIPID gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GainsBody {
    /// Proportional gain (dimensionless: m of correction per m of error).
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki_per_s: f64,
    /// Derivative gain, s.
    pub kd_s: f64,
}

impl From<Gains> for GainsBody {
    fn from(g: Gains) -> Self {
        GainsBody {
            kp: g.kp,
            ki_per_s: g.ki,
            kd_s: g.kd,
        }
    }
}

impl From<GainsBody> for Gains {
    fn from(g: GainsBody) -> Self {
        Gains {
            kp: g.kp,
            ki: g.ki_per_s,
            kd: g.kd_s,
        }
    }
}

/// One drive's executive PID filter, in the motion controller's units (paper Table I;
/// `server/control/src/executive.rs` gives the scaling to SI). The velocity and
/// acceleration feed-forward are not tuned here: they stay matched to the leg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ExecutiveBody {
    /// Proportional gain: DAC counts per encoder count of error (before the output
    /// gain). Positive.
    pub kp: f64,
    /// Integral gain: DAC counts per 2^8 counts·samples of summed error. Not negative.
    pub ki: f64,
    /// Derivative gain: DAC counts per count of error change over one 0.5 ms sample.
    /// Not negative.
    pub kd: f64,
}

/// The speed factors δ of the paper predictor's two serial tracking differentiators
/// (Eqs. 5–8); their steps and filter factors stay the profile's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DifferentiatorBody {
    /// δ of the first stage (virtual leg length), m/s². Positive.
    pub length_delta_m_s2: f64,
    /// δ of the second stage (virtual leg velocity), m/s³. Positive.
    pub rate_delta_m_s3: f64,
}

/// Every tuned value: the body of `PUT /gains`, and of `GET /gains` beside `current`.
/// A `PUT` gives every field (strict: an unknown field is refused).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GainsSettings {
    /// Whether the AIPID supervisor revises the plan.
    pub enabled: bool,
    /// Adaptation rate γ of Eq. 22, 1/s (0: fixed gains). Not negative.
    pub gamma_per_s: f64,
    /// The supervisor's initial gains of legs 1–6 (exactly six), each within
    /// [`min`, `max`]: where a run starts and what the leakage pulls each leg towards.
    #[schema(min_items = 6, max_items = 6)]
    pub initial: [GainsBody; 6],
    /// Lower clamps of the adapted gains (every leg).
    pub min: GainsBody,
    /// Upper clamps of the adapted gains (every leg).
    pub max: GainsBody,
    /// The six drives' executive filters, legs 1–6 (exactly six).
    #[schema(min_items = 6, max_items = 6)]
    pub executive: [ExecutiveBody; 6],
    /// The tracking differentiators' speed factors.
    pub differentiator: DifferentiatorBody,
}

impl GainsSettings {
    /// The settings of a gain set.
    pub fn of(g: &GainSet) -> Self {
        let s = &g.supervisor;
        GainsSettings {
            enabled: s.enabled,
            gamma_per_s: s.gamma,
            initial: s.initial.map(GainsBody::from),
            min: s.min.into(),
            max: s.max.into(),
            executive: g.executive.map(|e| ExecutiveBody {
                kp: e.kp,
                ki: e.ki,
                kd: e.kd,
            }),
            differentiator: DifferentiatorBody {
                length_delta_m_s2: g.length_td.delta(),
                rate_delta_m_s3: g.rate_td.delta(),
            },
        }
    }

    /// The profile keys these settings are saved as.
    pub(super) fn keys(&self) -> feedtrack_profile::GainKeys {
        let section = |b: GainsBody| feedtrack_profile::GainsSection {
            kp: b.kp,
            ki_per_s: b.ki_per_s,
            kd_s: b.kd_s,
        };
        feedtrack_profile::GainKeys {
            enabled: self.enabled,
            gamma_per_s: self.gamma_per_s,
            initial: self.initial.map(section),
            min: section(self.min),
            max: section(self.max),
            length_delta_m_s2: self.differentiator.length_delta_m_s2,
            rate_delta_m_s3: self.differentiator.rate_delta_m_s3,
            executive: self.executive.map(|e| [e.kp, e.ki, e.kd]),
        }
    }

    /// Every problem by the profile's own rules for these keys, each named by its field
    /// here and its key in the profile, in one message; `None` when there is none.
    fn problems(&self) -> Option<String> {
        let p: Vec<String> = self
            .keys()
            .problems()
            .into_iter()
            .map(|x| {
                format!(
                    "{} ({} in the profile): {}",
                    field_of(&x.path),
                    x.path,
                    x.message
                )
            })
            .collect();
        (!p.is_empty()).then(|| p.join("; "))
    }

    /// These settings on top of `base` (which gives what is not tuned here: ε, T, the
    /// leakage, the differentiators' steps, the feed-forward), validated.
    pub fn apply(&self, base: &GainSet) -> Result<GainSet, String> {
        if let Some(p) = self.problems() {
            return Err(p);
        }
        let mut g = *base;
        g.supervisor.enabled = self.enabled;
        g.supervisor.gamma = self.gamma_per_s;
        g.supervisor.initial = self.initial.map(Gains::from);
        g.supervisor.min = self.min.into();
        g.supervisor.max = self.max.into();
        for (e, body) in g.executive.iter_mut().zip(&self.executive) {
            e.kp = body.kp;
            e.ki = body.ki;
            e.kd = body.kd;
        }
        let d = &self.differentiator;
        g.length_td = base
            .length_td
            .with_delta(d.length_delta_m_s2)
            .map_err(|e| format!("differentiator.length_delta_m_s2: {e}"))?;
        g.rate_td = base
            .rate_td
            .with_delta(d.rate_delta_m_s3)
            .map_err(|e| format!("differentiator.rate_delta_m_s3: {e}"))?;
        g.validate().map_err(|e| e.to_string())?;
        Ok(g)
    }
}

/// The profile keys of a gain set.
pub(super) fn gain_keys(g: &GainSet) -> feedtrack_profile::GainKeys {
    GainsSettings::of(g).keys()
}

/// The field of [`GainsSettings`] that a profile key of [`feedtrack_profile::GainKeys`]
/// is: `supervisor.initial[2].kp` is `initial[2].kp`, `predictor.rate_delta_m_s3` is
/// `differentiator.rate_delta_m_s3`, `sim.actuators.kd[4]` is `executive[4].kd`.
fn field_of(key: &str) -> String {
    if let Some(rest) = key.strip_prefix("supervisor.") {
        return rest.to_string();
    }
    if let Some(rest) = key.strip_prefix("predictor.") {
        return format!("differentiator.{rest}");
    }
    if let Some((gain, leg)) = key
        .strip_prefix("sim.actuators.")
        .and_then(|rest| rest.split_once('['))
    {
        return format!("executive[{leg}.{gain}");
    }
    key.to_string()
}

/// The JSON of a gain set, as `PUT /gains` takes it (for the status of a run).
pub fn gains_json(g: &GainSet) -> serde_json::Value {
    serde_json::to_value(GainsSettings::of(g)).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_gain_key_is_named_as_its_field() {
        for (key, field) in [
            ("supervisor.gamma_per_s", "gamma_per_s"),
            ("supervisor.initial[2].kp", "initial[2].kp"),
            ("supervisor.min.kd_s", "min.kd_s"),
            (
                "predictor.rate_delta_m_s3",
                "differentiator.rate_delta_m_s3",
            ),
            ("sim.actuators.kd[4]", "executive[4].kd"),
        ] {
            assert_eq!(field_of(key), field);
        }
    }
}
