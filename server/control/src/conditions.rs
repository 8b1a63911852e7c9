//! What the controller reports about itself each tick: [`Alarms`], conditions that leave
//! it tracking, and the [`Fault`] that stops it. The interlocks raise both.

use crate::aipid::AipidError;
use crate::cable_robot::CableRobotError;
use crate::limits::LimitsError;
use crate::stewart::StewartError;

/// Conditions worth an operator's attention that do not stop tracking.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Alarms(u16);

impl Alarms {
    /// A leg command was clamped to its stroke, velocity or acceleration limit.
    pub const LEG_LIMITED: Alarms = Alarms(1);
    /// The desired platform pose left the task space and was clamped onto it.
    pub const WORKSPACE_CLAMPED: Alarms = Alarms(1 << 1);
    /// The predictor failed; the latest measurement was used instead.
    pub const PREDICTION_FALLBACK: Alarms = Alarms(1 << 2);
    /// A cabin sample was refused (out of order or non-finite).
    pub const BAD_CABIN_SAMPLE: Alarms = Alarms(1 << 3);
    /// The feed could not be reconstructed from the leg feedback.
    pub const FEED_MEASUREMENT_FAILED: Alarms = Alarms(1 << 4);
    /// The macro feedback correction is at its limit.
    pub const MACRO_CORRECTION_LIMITED: Alarms = Alarms(1 << 5);
    /// The sag-aware cable statics failed; straight-line lengths were commanded.
    pub const SAG_FALLBACK: Alarms = Alarms(1 << 6);
    /// A leg's measurement is more than the warning level from its command.
    pub const FOLLOWING_ERROR: Alarms = Alarms(1 << 7);
    /// A leg was measured moving faster than the warning speed.
    pub const LEG_OVERSPEED: Alarms = Alarms(1 << 8);
    /// A cable's tension is below the warning level: it is going slack.
    pub const CABLE_SLACK: Alarms = Alarms(1 << 9);
    /// A cable's tension is above the warning level.
    pub const CABLE_OVERLOAD: Alarms = Alarms(1 << 10);
    /// Two legs of the commanded pose have less than twice the required clearance
    /// between their bodies.
    pub const LEG_CLEARANCE_LOW: Alarms = Alarms(1 << 11);
    /// A joint of the commanded pose is beyond 90 % of its angle limit.
    pub const JOINT_NEAR_LIMIT: Alarms = Alarms(1 << 12);

    /// No alarm.
    pub const fn empty() -> Self {
        Alarms(0)
    }
    /// Whether every alarm in `other` is raised here.
    pub fn contains(self, other: Alarms) -> bool {
        self.0 & other.0 == other.0
    }
    /// Whether no alarm is raised.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// The raw bits, for storage.
    pub fn bits(self) -> u16 {
        self.0
    }
    pub(crate) fn raise(&mut self, other: Alarms) {
        self.0 |= other.0;
    }
}

/// Why the controller cannot go on tracking. The loop reacts with a controlled stop.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Fault {
    /// No cabin measurement has arrived yet.
    #[error("no cabin measurement")]
    NoCabinMeasurement,
    /// The latest cabin measurement is older than the tracker timeout.
    #[error("cabin measurement is {age_s:.3} s old")]
    TrackerTimeout {
        /// Its age, s.
        age_s: f64,
    },
    /// A leg measurement was NaN or infinite.
    #[error("non-finite leg measurement")]
    NonFiniteLegs,
    /// The desired platform pose is beyond the task space by more than the margin.
    #[error("desired platform pose {distance_m:.4} m from home is outside the task space")]
    Workspace {
        /// Its distance from home, m.
        distance_m: f64,
    },
    /// The leg commands cannot be met within the limits.
    #[error("leg command beyond limits: {0}")]
    Limits(LimitsError),
    /// The desired pose could not be built (non-finite prediction).
    #[error("desired feed pose could not be computed")]
    DesiredPose,
    /// The cable commands could not be computed at all.
    #[error("cable command failed: {0}")]
    Cables(CableRobotError),
    /// The supervisor refused its inputs.
    #[error("supervisor: {0}")]
    Supervisor(AipidError),
    /// A leg stayed too far from its command for the hold time.
    #[error("leg {leg} following error {:.2} mm beyond its limit", error_m * 1e3)]
    FollowingError {
        /// The leg, 1–6.
        leg: u8,
        /// |command − measurement|, m.
        error_m: f64,
    },
    /// A leg was measured moving faster than a drive can be commanded to: a runaway.
    #[error("leg {leg} measured at {:.0} mm/s: runaway drive", speed_m_s * 1e3)]
    LegRunaway {
        /// The leg, 1–6.
        leg: u8,
        /// Its measured speed, m/s.
        speed_m_s: f64,
    },
    /// A cable's tension stayed outside its range for the hold time.
    #[error("cable {cable} tension {tension_n:.0} N outside its range")]
    CableTension {
        /// The cable, 1–6.
        cable: u8,
        /// Its tension, N.
        tension_n: f64,
    },
    /// A cable tension reading was NaN or infinite.
    #[error("non-finite cable tension reading")]
    NonFiniteTensions,
    /// A leg or cable command came out NaN or infinite; the last good ones hold.
    #[error("non-finite command")]
    NonFiniteCommand,
    /// The shaped leg commands would put the platform where two legs' bodies come
    /// closer than the clearance, or a joint beyond its angle (or the commanded pose
    /// could not be solved to check it); the last good commands hold.
    #[error("leg command refused: {0}")]
    Buildability(StewartError),
}
