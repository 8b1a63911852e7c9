//! Injected device faults: what a drill or a test makes the simulated devices do wrong,
//! each from a start time (plant time) for a duration.
//!
//! The table has a fixed number of slots, so injecting, clearing and applying faults
//! allocate nothing and can happen between two ticks of the real-time loop. A fault
//! whose end has passed frees its slot for the next one. Everything here is
//! deterministic: the only randomness (the tracker's noise burst) comes from the
//! plant's seeded source.

use nalgebra::Vector3;

/// Faults the table holds at once.
pub const FAULT_SLOTS: usize = 16;

/// Longest duration a fault may have, s (a day: long enough for any drill, short
/// enough that `start + duration` stays exact).
pub const MAX_FAULT_DURATION_S: f64 = 86_400.0;

/// What an encoder that has lost its signal reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncoderFailure {
    /// The reading is not a number.
    NotANumber,
    /// The reading stays at its last value while the leg moves on.
    Frozen,
}

impl EncoderFailure {
    /// The profile and API name.
    pub fn name(self) -> &'static str {
        match self {
            EncoderFailure::NotANumber => "nan",
            EncoderFailure::Frozen => "frozen",
        }
    }
}

/// One kind of device fault with its parameters (SI units; legs and winches 0–5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The laser tracker delivers no sample (its beam is blocked).
    TrackerDropout,
    /// The tracker's samples carry extra normal noise: `sigma_m` on each position
    /// component, `sigma_rad` on each rotation component.
    TrackerNoise {
        /// Position noise, m.
        sigma_m: f64,
        /// Orientation noise, rad.
        sigma_rad: f64,
    },
    /// Leg `leg` stops moving (a seized screw or a brake that fell in); its drive
    /// still pushes.
    ActuatorStall {
        /// The leg, 0–5.
        leg: usize,
    },
    /// Leg `leg`'s encoder reading, as the controller receives it, fails; the drive's
    /// own loop goes on with its motor encoder.
    EncoderLoss {
        /// The leg, 0–5.
        leg: usize,
        /// What the reading becomes.
        reading: EncoderFailure,
    },
    /// Cable `winch` slips on its drum and pays out at `speed_m_per_s` (m/s, positive
    /// paying out) whatever the drive does.
    WinchSlip {
        /// The winch, 0–5.
        winch: usize,
        /// Slip speed, m/s.
        speed_m_per_s: f64,
    },
    /// Winch `winch` stops dead (drive tripped, brake on).
    WinchStop {
        /// The winch, 0–5.
        winch: usize,
    },
    /// An extra force on the cabin at its centre of pressure, global frame, N, rising
    /// and falling on half-cosines of `rise_s` at each end.
    Gust {
        /// Peak force, N, global.
        force_n: Vector3<f64>,
        /// Rise (and fall) time, s.
        rise_s: f64,
    },
}

impl FaultKind {
    /// The profile and API name.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::TrackerDropout => "tracker_dropout",
            FaultKind::TrackerNoise { .. } => "tracker_noise",
            FaultKind::ActuatorStall { .. } => "actuator_stall",
            FaultKind::EncoderLoss { .. } => "encoder_loss",
            FaultKind::WinchSlip { .. } => "winch_slip",
            FaultKind::WinchStop { .. } => "winch_stop",
            FaultKind::Gust { .. } => "gust",
        }
    }
}

/// A fault with its time window on the plant's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InjectedFault {
    /// What goes wrong.
    pub kind: FaultKind,
    /// When it starts, s (plant time).
    pub start_s: f64,
    /// How long it lasts, s.
    pub duration_s: f64,
}

/// Why a fault was refused; the table did not change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum FaultError {
    /// Every slot holds a fault that is active or still to come.
    #[error("the fault table is full ({FAULT_SLOTS} active or scheduled faults)")]
    TableFull,
    /// A parameter is out of its range; the name says which.
    #[error("{0}")]
    InvalidParameter(&'static str),
}

impl InjectedFault {
    /// Checks the parameters; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), FaultError> {
        use FaultError::InvalidParameter as Bad;
        if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            return Err(Bad("start_s must be a non-negative number of seconds"));
        }
        if !(self.duration_s.is_finite()
            && self.duration_s > 0.0
            && self.duration_s <= MAX_FAULT_DURATION_S)
        {
            return Err(Bad("duration_s must be positive and at most 86400 s"));
        }
        let index_ok = |i: usize| i < 6;
        match self.kind {
            FaultKind::TrackerDropout => {}
            FaultKind::TrackerNoise { sigma_m, sigma_rad } => {
                if !(sigma_m.is_finite() && (0.0..=1.0).contains(&sigma_m)) {
                    return Err(Bad("sigma_mm must lie within [0, 1000] mm"));
                }
                if !(sigma_rad.is_finite() && (0.0..=0.1).contains(&sigma_rad)) {
                    return Err(Bad("sigma_mrad must lie within [0, 100] mrad"));
                }
            }
            FaultKind::ActuatorStall { leg } | FaultKind::EncoderLoss { leg, .. } => {
                if !index_ok(leg) {
                    return Err(Bad("leg must be 1 to 6"));
                }
            }
            FaultKind::WinchSlip {
                winch,
                speed_m_per_s,
            } => {
                if !index_ok(winch) {
                    return Err(Bad("winch must be 1 to 6"));
                }
                if !(speed_m_per_s.is_finite() && speed_m_per_s.abs() <= 1.0) {
                    return Err(Bad("speed_m_s must lie within [-1, 1] m/s"));
                }
            }
            FaultKind::WinchStop { winch } => {
                if !index_ok(winch) {
                    return Err(Bad("winch must be 1 to 6"));
                }
            }
            FaultKind::Gust { force_n, rise_s } => {
                if !(force_n.iter().all(|f| f.is_finite()) && force_n.norm() <= 10_000.0) {
                    return Err(Bad("force_n must be finite and at most 10000 N"));
                }
                if !(rise_s.is_finite() && rise_s >= 0.0 && 2.0 * rise_s <= self.duration_s) {
                    return Err(Bad(
                        "rise_s must be non-negative and at most half the duration",
                    ));
                }
            }
        }
        Ok(())
    }

    /// When it ends, s.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }

    /// Whether it acts at `t_s`.
    pub fn active_at(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.end_s()
    }
}

/// The fault slots.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FaultTable {
    slots: [Option<InjectedFault>; FAULT_SLOTS],
}

/// What the active faults do at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Effects {
    pub(crate) tracker_blocked: bool,
    pub(crate) tracker_sigma_m: f64,
    pub(crate) tracker_sigma_rad: f64,
    pub(crate) stalled: [bool; 6],
    pub(crate) encoder: [Option<EncoderFailure>; 6],
    pub(crate) winch_slip_m_per_s: [f64; 6],
    pub(crate) winch_stopped: [bool; 6],
}

impl FaultTable {
    /// Adds `fault` into a free slot (one that is empty or whose fault ended before
    /// `now_s`); returns the slot.
    pub fn insert(&mut self, fault: InjectedFault, now_s: f64) -> Result<usize, FaultError> {
        fault.validate()?;
        let slot = self
            .slots
            .iter()
            .position(|s| s.is_none_or(|f| f.end_s() <= now_s))
            .ok_or(FaultError::TableFull)?;
        self.slots[slot] = Some(fault);
        Ok(slot)
    }

    /// The same faults, every one `offset_s` later (s): a batch run's track time
    /// starts after its settling.
    pub fn shifted(&self, offset_s: f64) -> Self {
        let mut t = *self;
        for f in t.slots.iter_mut().flatten() {
            f.start_s += offset_s;
        }
        t
    }

    /// Removes every fault; the devices behave again from the next step.
    pub fn clear(&mut self) {
        self.slots = [None; FAULT_SLOTS];
    }

    /// Every fault in the table, including ended ones not yet overwritten.
    pub fn iter(&self) -> impl Iterator<Item = &InjectedFault> {
        self.slots.iter().flatten()
    }

    /// Whether any fault is active or scheduled at `now_s`.
    pub fn any_pending(&self, now_s: f64) -> bool {
        self.iter().any(|f| f.end_s() > now_s)
    }

    pub(crate) fn effects(&self, t_s: f64) -> Effects {
        let mut e = Effects::default();
        for f in self.iter().filter(|f| f.active_at(t_s)) {
            match f.kind {
                FaultKind::TrackerDropout => e.tracker_blocked = true,
                FaultKind::TrackerNoise { sigma_m, sigma_rad } => {
                    // Independent bursts add in variance.
                    e.tracker_sigma_m = e.tracker_sigma_m.hypot(sigma_m);
                    e.tracker_sigma_rad = e.tracker_sigma_rad.hypot(sigma_rad);
                }
                FaultKind::ActuatorStall { leg } => e.stalled[leg] = true,
                FaultKind::EncoderLoss { leg, reading } => {
                    // NaN wins over frozen: it is the louder failure.
                    if e.encoder[leg] != Some(EncoderFailure::NotANumber) {
                        e.encoder[leg] = Some(reading);
                    }
                }
                FaultKind::WinchSlip {
                    winch,
                    speed_m_per_s,
                } => e.winch_slip_m_per_s[winch] += speed_m_per_s,
                FaultKind::WinchStop { winch } => e.winch_stopped[winch] = true,
                FaultKind::Gust { .. } => {}
            }
        }
        e
    }

    /// The sum of the active gusts' forces at `t_s`, N, global.
    pub(crate) fn gust_force_n(&self, t_s: f64) -> Vector3<f64> {
        let mut total = Vector3::zeros();
        for f in self.iter().filter(|f| f.active_at(t_s)) {
            if let FaultKind::Gust { force_n, rise_s } = f.kind {
                let x = t_s - f.start_s;
                let edge = if rise_s > 0.0 {
                    (x / rise_s)
                        .min((f.duration_s - x) / rise_s)
                        .clamp(0.0, 1.0)
                } else {
                    1.0
                };
                total += force_n * (0.5 * (1.0 - (std::f64::consts::PI * edge).cos()));
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dropout(start_s: f64, duration_s: f64) -> InjectedFault {
        InjectedFault {
            kind: FaultKind::TrackerDropout,
            start_s,
            duration_s,
        }
    }

    #[test]
    fn a_full_table_refuses_and_an_ended_fault_frees_its_slot() {
        let mut t = FaultTable::default();
        for i in 0..FAULT_SLOTS {
            assert_eq!(t.insert(dropout(i as f64, 1.0), 0.0), Ok(i));
        }
        assert_eq!(t.insert(dropout(0.0, 1.0), 0.5), Err(FaultError::TableFull));
        // At 1.0 s the first one has ended.
        assert_eq!(t.insert(dropout(5.0, 1.0), 1.0), Ok(0));
        t.clear();
        assert_eq!(t.iter().count(), 0);
    }

    #[test]
    fn bad_parameters_are_named_and_change_nothing() {
        let mut t = FaultTable::default();
        let bad = InjectedFault {
            kind: FaultKind::ActuatorStall { leg: 6 },
            start_s: 0.0,
            duration_s: 1.0,
        };
        assert_eq!(
            t.insert(bad, 0.0),
            Err(FaultError::InvalidParameter("leg must be 1 to 6"))
        );
        assert!(t.insert(dropout(0.0, f64::NAN), 0.0).is_err());
        assert!(t.insert(dropout(-1.0, 1.0), 0.0).is_err());
        assert_eq!(t.iter().count(), 0);
    }

    #[test]
    fn a_gust_rises_holds_and_falls_on_half_cosines() {
        let mut t = FaultTable::default();
        let gust = InjectedFault {
            kind: FaultKind::Gust {
                force_n: Vector3::new(100.0, 0.0, 0.0),
                rise_s: 1.0,
            },
            start_s: 10.0,
            duration_s: 5.0,
        };
        t.insert(gust, 0.0).unwrap();
        let f = |s: f64| t.gust_force_n(s).x;
        assert_eq!(f(9.99), 0.0);
        assert!((f(10.5) - 50.0).abs() < 1e-9);
        assert!((f(12.0) - 100.0).abs() < 1e-9);
        assert!((f(14.5) - 50.0).abs() < 1e-9);
        assert_eq!(f(15.0), 0.0);
    }
}
