//! `[interlocks]` and `[[sim.faults]]`: the interlocks' levels, and device faults the
//! simulator schedules from the start. [`FaultSpec`] is also the body of
//! `POST /api/v1/faults`, so the profile and the API check a fault the same way.

use feedtrack_control::interlocks::InterlockConfig;
use feedtrack_plant::faults::{EncoderFailure, FaultKind, FaultTable, InjectedFault};
use nalgebra::Vector3;

use super::*;

section! {
    /// `[interlocks]` (optional; absent: [`InterlockConfig::fifty_metre_model`]). Each
    /// warning lies inside its fault level.
    pub struct InterlocksSection {
        pub following_warning_mm: f64 => NonNegative,
        pub following_limit_mm: f64 => NonNegative,
        pub following_hold_ms: f64 => NonNegative,
        pub leg_speed_warning_mm_s: f64 => NonNegative,
        pub leg_speed_limit_mm_s: f64 => NonNegative,
        pub leg_speed_hold_ms: f64 => NonNegative,
        pub tension_warning_min_n: f64 => NonNegative,
        pub tension_warning_max_n: f64 => NonNegative,
        pub tension_limit_min_n: f64 => NonNegative,
        pub tension_limit_max_n: f64 => NonNegative,
        pub tension_hold_ms: f64 => NonNegative,
    }
}

impl InterlocksSection {
    /// In SI units.
    pub fn config(&self) -> InterlockConfig {
        InterlockConfig {
            following_warning_m: self.following_warning_mm * 1e-3,
            following_limit_m: self.following_limit_mm * 1e-3,
            following_hold_s: self.following_hold_ms * 1e-3,
            leg_speed_warning_m_s: self.leg_speed_warning_mm_s * 1e-3,
            leg_speed_limit_m_s: self.leg_speed_limit_mm_s * 1e-3,
            leg_speed_hold_s: self.leg_speed_hold_ms * 1e-3,
            tension_warning_min_n: self.tension_warning_min_n,
            tension_warning_max_n: self.tension_warning_max_n,
            tension_limit_min_n: self.tension_limit_min_n,
            tension_limit_max_n: self.tension_limit_max_n,
            tension_hold_s: self.tension_hold_ms * 1e-3,
        }
    }
}

/// The profile key of an [`InterlockConfig`] field.
fn interlock_key(si_name: &str) -> &'static str {
    match si_name {
        "following_warning_m" => "following_warning_mm",
        "following_limit_m" => "following_limit_mm",
        "following_hold_s" => "following_hold_ms",
        "leg_speed_warning_m_s" => "leg_speed_warning_mm_s",
        "leg_speed_limit_m_s" => "leg_speed_limit_mm_s",
        "leg_speed_hold_s" => "leg_speed_hold_ms",
        "tension_warning_max_n" => "tension_warning_max_n",
        "tension_limit_min_n" => "tension_limit_min_n",
        "tension_limit_max_n" => "tension_limit_max_n",
        "tension_hold_s" => "tension_hold_ms",
        _ => "tension_warning_min_n",
    }
}

/// One device fault, as a profile's `[[sim.faults]]` entry or the API's request.
/// Legs and winches are numbered 1–6; each kind takes only its own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// tracker_dropout, tracker_noise, actuator_stall, encoder_loss, winch_slip,
    /// winch_stop or gust.
    pub kind: String,
    /// Start, s: track time in a batch run; in `serve`, seconds after the loop starts
    /// (profile) or the current run's track time (API; absent: now).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_s: Option<f64>,
    /// How long it lasts, s (at most 86400).
    pub duration_s: f64,
    /// tracker_noise: extra position noise, mm (σ per component).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_mm: Option<f64>,
    /// tracker_noise: extra orientation noise, mrad (σ per component; absent: 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_mrad: Option<f64>,
    /// actuator_stall, encoder_loss: the leg, 1–6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg: Option<u32>,
    /// encoder_loss: "nan" or "frozen".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading: Option<String>,
    /// winch_slip, winch_stop: the winch, 1–6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub winch: Option<u32>,
    /// winch_slip: slip speed, m/s (positive paying out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// gust: peak force on the cabin, N, global (x north, y west, z up).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_n: Option<[f64; 3]>,
    /// gust: rise and fall time, s (absent: 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rise_s: Option<f64>,
}

/// The kinds [`FaultSpec::kind`] names.
pub const FAULT_KINDS: [&str; 7] = [
    "tracker_dropout",
    "tracker_noise",
    "actuator_stall",
    "encoder_loss",
    "winch_slip",
    "winch_stop",
    "gust",
];

/// A problem with one field of a [`FaultSpec`]: the field's name and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaultSpecError {
    /// The field.
    pub field: &'static str,
    /// What is wrong with it.
    pub message: String,
}

impl std::fmt::Display for FaultSpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

fn bad(field: &'static str, message: impl Into<String>) -> FaultSpecError {
    FaultSpecError {
        field,
        message: message.into(),
    }
}

impl FaultSpec {
    /// The fault's kind with its parameters in SI units, every field checked: a
    /// parameter of another kind, a missing one or one out of range is named.
    pub fn fault_kind(&self) -> Result<FaultKind, FaultSpecError> {
        let kind = self.kind.as_str();
        let own: &[&str] = match kind {
            "tracker_dropout" => &[],
            "tracker_noise" => &["sigma_mm", "sigma_mrad"],
            "actuator_stall" => &["leg"],
            "encoder_loss" => &["leg", "reading"],
            "winch_slip" => &["winch", "speed_m_s"],
            "winch_stop" => &["winch"],
            "gust" => &["force_n", "rise_s"],
            _ => {
                return Err(bad(
                    "kind",
                    format!(
                        "unknown fault kind {kind:?} (known: {})",
                        FAULT_KINDS.join(", ")
                    ),
                ));
            }
        };
        for (name, present) in [
            ("sigma_mm", self.sigma_mm.is_some()),
            ("sigma_mrad", self.sigma_mrad.is_some()),
            ("leg", self.leg.is_some()),
            ("reading", self.reading.is_some()),
            ("winch", self.winch.is_some()),
            ("speed_m_s", self.speed_m_s.is_some()),
            ("force_n", self.force_n.is_some()),
            ("rise_s", self.rise_s.is_some()),
        ] {
            if present && !own.contains(&name) {
                return Err(bad(name, format!("is not a parameter of {kind}")));
            }
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 86_400.0) {
            return Err(bad(
                "duration_s",
                format!("must lie within (0, 86400] s, is {}", self.duration_s),
            ));
        }
        if let Some(t) = self.start_s
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(bad(
                "start_s",
                format!("must be a non-negative number, is {t}"),
            ));
        }
        let index = |field: &'static str, v: Option<u32>| match v {
            Some(i @ 1..=6) => Ok(i as usize - 1),
            Some(i) => Err(bad(field, format!("must be 1 to 6, is {i}"))),
            None => Err(bad(field, format!("is required for {kind}"))),
        };
        let within = |field: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(bad(field, format!("must lie within [{lo}, {hi}], is {v}")))
            }
        };
        Ok(match kind {
            "tracker_dropout" => FaultKind::TrackerDropout,
            "tracker_noise" => {
                let sigma_mm = self
                    .sigma_mm
                    .ok_or_else(|| bad("sigma_mm", "is required for tracker_noise"))?;
                FaultKind::TrackerNoise {
                    sigma_m: within("sigma_mm", sigma_mm, 0.0, 1000.0)? * 1e-3,
                    sigma_rad: within("sigma_mrad", self.sigma_mrad.unwrap_or(0.0), 0.0, 100.0)?
                        * 1e-3,
                }
            }
            "actuator_stall" => FaultKind::ActuatorStall {
                leg: index("leg", self.leg)?,
            },
            "encoder_loss" => FaultKind::EncoderLoss {
                leg: index("leg", self.leg)?,
                reading: match self.reading.as_deref() {
                    Some("nan") => EncoderFailure::NotANumber,
                    Some("frozen") => EncoderFailure::Frozen,
                    Some(other) => {
                        return Err(bad(
                            "reading",
                            format!("must be \"nan\" or \"frozen\", is {other:?}"),
                        ));
                    }
                    None => return Err(bad("reading", "is required for encoder_loss")),
                },
            },
            "winch_slip" => FaultKind::WinchSlip {
                winch: index("winch", self.winch)?,
                speed_m_per_s: within(
                    "speed_m_s",
                    self.speed_m_s
                        .ok_or_else(|| bad("speed_m_s", "is required for winch_slip"))?,
                    -1.0,
                    1.0,
                )?,
            },
            "winch_stop" => FaultKind::WinchStop {
                winch: index("winch", self.winch)?,
            },
            _ => {
                let f = self
                    .force_n
                    .ok_or_else(|| bad("force_n", "is required for gust"))?;
                let force_n = Vector3::from(f);
                if !(force_n.iter().all(|x| x.is_finite()) && force_n.norm() <= 10_000.0) {
                    return Err(bad("force_n", "must be finite and at most 10000 N"));
                }
                let rise_s = self.rise_s.unwrap_or(0.0);
                if !(rise_s.is_finite() && rise_s >= 0.0 && 2.0 * rise_s <= self.duration_s) {
                    return Err(bad(
                        "rise_s",
                        format!("must lie within [0, duration_s / 2], is {rise_s}"),
                    ));
                }
                FaultKind::Gust { force_n, rise_s }
            }
        })
    }
}

impl Profile {
    /// The interlocks' levels: `[interlocks]`, or the 50 m model's.
    pub fn interlock_config(&self) -> InterlockConfig {
        self.interlocks
            .as_ref()
            .map_or_else(InterlockConfig::fifty_metre_model, |s| s.config())
    }

    pub(super) fn interlock_problems(&self, p: &mut Checker) {
        let Some(s) = &self.interlocks else { return };
        // Every key on its own first, so each bad number is named, not only the first.
        let before = p.problems.len();
        s.check_keys("interlocks", Rule::Any, p);
        let numbers = p.problems.len() == before;
        if numbers && let Err(name) = self.interlock_config().validate() {
            p.push(
                &format!("interlocks.{}", interlock_key(name)),
                "must lie inside its fault level (warning ≤ limit; tension limits outside the warning band)"
                    .to_string(),
            );
        }
    }

    pub(super) fn sim_fault_problems(&self, sim: &SimSection, p: &mut Checker) {
        if sim.faults.len() > feedtrack_plant::faults::FAULT_SLOTS {
            p.push(
                "sim.faults",
                format!(
                    "at most {} faults, has {}",
                    feedtrack_plant::faults::FAULT_SLOTS,
                    sim.faults.len()
                ),
            );
        }
        for (i, f) in sim.faults.iter().enumerate() {
            if let Err(e) = f.fault_kind() {
                p.push(&format!("sim.faults[{i}].{}", e.field), e.message);
            } else if f.start_s.is_none() {
                p.push(
                    &format!("sim.faults[{i}].start_s"),
                    "is required in a profile".to_string(),
                );
            }
        }
    }

    /// `[[sim.faults]]` as the plant's table, each starting at its `start_s` (s, plant
    /// time; a batch run shifts them by its settling time).
    pub(super) fn sim_fault_table(&self) -> anyhow::Result<FaultTable> {
        let mut table = FaultTable::default();
        let Some(sim) = &self.sim else {
            return Ok(table);
        };
        for (i, f) in sim.faults.iter().enumerate() {
            let kind = f
                .fault_kind()
                .map_err(|e| anyhow::anyhow!("sim.faults[{i}].{e}"))?;
            table
                .insert(
                    InjectedFault {
                        kind,
                        start_s: f.start_s.unwrap_or(0.0),
                        duration_s: f.duration_s,
                    },
                    0.0,
                )
                .map_err(|e| anyhow::anyhow!("sim.faults[{i}]: {e}"))?;
        }
        Ok(table)
    }
}
