//! Where the machine can hold the feed: the checks of one planned cabin pose against
//! the macro side's limits — positive, bounded cable tensions with margin, cables clear
//! of each other and of the cabin's shell (as their sagging curves), the laser tracker
//! within its rated range — and the Stewart platform's planned pose against its own.
//!
//! The track preflight runs [`check_cabin_pose`] along a track before anything moves;
//! the workspace map runs it on a grid of the focal surface. It allocates nothing.

use nalgebra::Point3;

use crate::Pose;
use crate::cable_robot::{CABLES, CURVE_POINTS, CableRobot, SagStatics, Wrench};
use crate::segments::polyline_distance;
use crate::stewart::Stewart;

/// What a planned pose must leave in hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceLimits {
    /// Smallest cable tension at the cabin accepted on a plan, N: above the slack
    /// alarm with margin for wind and the platform's reaction.
    pub min_tension_n: f64,
    /// Largest cable tension at a winch accepted on a plan, N.
    pub max_tension_n: f64,
    /// Diameter of a cable, m.
    pub cable_diameter_m: f64,
    /// Gap required between the surfaces of two cables, m.
    pub cable_clearance_m: f64,
    /// Smallest angle between two cables that share an attachment point, rad.
    pub shared_attachment_angle_rad: f64,
    /// Radius of the cabin's hemispherical shell about the cabin frame's origin, m.
    pub shell_radius_m: f64,
    /// Smallest angle between a cable leaving the cabin and the shell's tangent plane
    /// there, rad: a cable that grazes the shell rubs it when the cabin sways.
    pub shell_angle_rad: f64,
    /// Where the laser tracker stands, global frame, m.
    pub tracker_station_m: Point3<f64>,
    /// The tracker's rated range (half its measuring diameter), m.
    pub tracker_range_m: f64,
    /// Largest zenith angle of the source the machine is built for, rad.
    pub max_zenith_rad: f64,
}

impl WorkspaceLimits {
    /// The 50 m model: tensions within [150 N, 1 kN] (the slack alarm of 100 N and
    /// the overload alarm of 1.5 kN, each with half of it again as margin), Ø 10.42 mm
    /// rope with 50 mm (five diameters) between cables where they cross, under a metre
    /// from the cabin, 30° between cables sharing a point, the Ø 1 m
    /// shell left at 2° at least (twice the paper's 0.8° cabin pitch error, and
    /// margin), the API Tracker 3 (30 m measuring diameter) on a 5 m
    /// pillar at the bottom of the dish, sources up to 40° from the zenith (FAST's).
    pub fn fifty_metre_model() -> Self {
        WorkspaceLimits {
            min_tension_n: 150.0,
            max_tension_n: 1000.0,
            cable_diameter_m: 0.010_42,
            cable_clearance_m: 0.05,
            shared_attachment_angle_rad: 30f64.to_radians(),
            shell_radius_m: 0.5,
            shell_angle_rad: 2f64.to_radians(),
            tracker_station_m: Point3::new(0.0, 0.0, 5.0),
            tracker_range_m: 15.0,
            max_zenith_rad: 40f64.to_radians(),
        }
    }

    /// The first value that is non-finite or out of its range, by name.
    pub fn validate(&self) -> Result<(), &'static str> {
        let checks = [
            ("min_tension_n", self.min_tension_n > 0.0),
            ("max_tension_n", self.max_tension_n > self.min_tension_n),
            ("cable_diameter_m", self.cable_diameter_m > 0.0),
            ("cable_clearance_m", self.cable_clearance_m >= 0.0),
            (
                "shared_attachment_angle_rad",
                (0.0..=std::f64::consts::PI).contains(&self.shared_attachment_angle_rad),
            ),
            ("shell_radius_m", self.shell_radius_m > 0.0),
            (
                "shell_angle_rad",
                (0.0..std::f64::consts::FRAC_PI_2).contains(&self.shell_angle_rad),
            ),
            (
                "tracker_station_m",
                self.tracker_station_m.iter().all(|v| v.is_finite()),
            ),
            ("tracker_range_m", self.tracker_range_m > 0.0),
            (
                "max_zenith_rad",
                self.max_zenith_rad > 0.0 && self.max_zenith_rad < std::f64::consts::FRAC_PI_2,
            ),
        ];
        match checks.iter().find(|(_, ok)| !ok) {
            Some((name, _)) => Err(name),
            None => Ok(()),
        }
    }
}

/// A limit of the workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Limit {
    /// No tension-only balance of the cabin: the sag-aware statics failed.
    CableStatics,
    /// A cable's tension is below the minimum.
    TensionLow,
    /// A cable's tension is above the maximum.
    TensionHigh,
    /// Two cables come too close.
    CableClearance,
    /// A cable leaves the cabin too close to its shell, or passes through it.
    CableShell,
    /// The cabin is beyond the tracker's rated range.
    TrackerRange,
    /// The source is farther from the zenith than the machine is built for.
    Zenith,
    /// The Stewart platform's planned pose fails one of its limits.
    Stewart,
}

impl Limit {
    /// Every limit, in the order [`check_cabin_pose`] checks them.
    pub const ALL: [Limit; 8] = [
        Limit::Zenith,
        Limit::CableStatics,
        Limit::TensionLow,
        Limit::TensionHigh,
        Limit::CableClearance,
        Limit::CableShell,
        Limit::TrackerRange,
        Limit::Stewart,
    ];

    /// The limit's name in refusals and in the workspace map.
    pub fn name(self) -> &'static str {
        match self {
            Limit::CableStatics => "cable workspace",
            Limit::TensionLow => "cable tension low",
            Limit::TensionHigh => "cable tension high",
            Limit::CableClearance => "cable clearance",
            Limit::CableShell => "cable and cabin shell",
            Limit::TrackerRange => "tracker range",
            Limit::Zenith => "zenith angle",
            Limit::Stewart => "stewart platform",
        }
    }
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The measured value of each limit at one pose, with its margin: the fraction of the
/// limit left in hand (negative: violated). The margin of an unmeasured limit (the
/// statics failed before it) is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CabinPoseMargins {
    /// The sag-aware statics at the pose, when they solved.
    pub statics: Option<SagStatics>,
    /// Zenith angle of the feed's axis, rad.
    pub zenith_rad: f64,
    /// Smallest tension at the cabin and the cable (1–6), N.
    pub min_tension: (u8, f64),
    /// Largest tension at a winch and the cable, N.
    pub max_tension: (u8, f64),
    /// Smallest gap between two cables' surfaces (pairs not sharing a point), the two
    /// cables, m.
    pub cable_gap: ([u8; 2], f64),
    /// Smallest angle between two cables sharing a point, and the two, rad.
    pub shared_angle: ([u8; 2], f64),
    /// Smallest angle of a cable above the shell's tangent plane (negative: it passes
    /// through the shell), and the cable, rad.
    pub shell_angle: (u8, f64),
    /// Distance from the tracker to the cabin, m.
    pub tracker_range_m: f64,
    /// The Stewart platform's planned pose: its refusal, if any.
    pub stewart: Result<(), crate::stewart::StewartError>,
}

/// How far a limit is from failing at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// Which limit.
    pub limit: Limit,
    /// The fraction of the limit in hand: (limit − value)/limit for an upper bound,
    /// (value − limit)/limit for a lower one; negative when violated, NaN when not
    /// measured.
    pub fraction: f64,
}

impl CabinPoseMargins {
    /// Each limit's margin, in [`Limit::ALL`] order.
    pub fn margins(&self, limits: &WorkspaceLimits) -> [Margin; 8] {
        let upper = |value: f64, bound: f64| (bound - value) / bound;
        let lower = |value: f64, bound: f64| (value - bound) / bound;
        let need_gap = limits.cable_clearance_m.max(f64::MIN_POSITIVE);
        let fraction = |limit| match limit {
            Limit::Zenith => upper(self.zenith_rad, limits.max_zenith_rad),
            Limit::CableStatics => {
                if self.statics.is_some() {
                    1.0
                } else {
                    -1.0
                }
            }
            Limit::TensionLow => lower(self.min_tension.1, limits.min_tension_n),
            Limit::TensionHigh => upper(self.max_tension.1, limits.max_tension_n),
            Limit::CableClearance => {
                let gap = lower(self.cable_gap.1, need_gap);
                let angle = lower(self.shared_angle.1, limits.shared_attachment_angle_rad);
                gap.min(angle)
            }
            Limit::CableShell => lower(self.shell_angle.1, limits.shell_angle_rad),
            Limit::TrackerRange => upper(self.tracker_range_m, limits.tracker_range_m),
            Limit::Stewart => {
                if self.stewart.is_ok() {
                    1.0
                } else {
                    -1.0
                }
            }
        };
        Limit::ALL.map(|limit| Margin {
            limit,
            fraction: fraction(limit),
        })
    }

    /// The first limit violated, in [`Limit::ALL`] order, with the numbers.
    pub fn first_failure(&self, limits: &WorkspaceLimits) -> Option<(Limit, Failure)> {
        let m = self.margins(limits);
        let failed = m.iter().find(|m| m.fraction.is_nan() || m.fraction < 0.0)?;
        let f = match failed.limit {
            Limit::Zenith => Failure::Zenith {
                zenith_rad: self.zenith_rad,
                max_rad: limits.max_zenith_rad,
            },
            Limit::CableStatics => Failure::CableStatics,
            Limit::TensionLow => Failure::Tension {
                cable: self.min_tension.0,
                tension_n: self.min_tension.1,
                bound_n: limits.min_tension_n,
            },
            Limit::TensionHigh => Failure::Tension {
                cable: self.max_tension.0,
                tension_n: self.max_tension.1,
                bound_n: limits.max_tension_n,
            },
            Limit::CableClearance => {
                if self.cable_gap.1 < limits.cable_clearance_m {
                    Failure::CableGap {
                        cables: self.cable_gap.0,
                        gap_m: self.cable_gap.1,
                        min_m: limits.cable_clearance_m,
                    }
                } else {
                    Failure::SharedAngle {
                        cables: self.shared_angle.0,
                        angle_rad: self.shared_angle.1,
                        min_rad: limits.shared_attachment_angle_rad,
                    }
                }
            }
            Limit::CableShell => Failure::Shell {
                cable: self.shell_angle.0,
                angle_rad: self.shell_angle.1,
                min_rad: limits.shell_angle_rad,
            },
            Limit::TrackerRange => Failure::TrackerRange {
                range_m: self.tracker_range_m,
                rated_m: limits.tracker_range_m,
            },
            Limit::Stewart => match self.stewart {
                Err(e) => Failure::Stewart(e),
                Ok(()) => return None,
            },
        };
        Some((failed.limit, f))
    }
}

/// The numbers of a violated limit.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Failure {
    /// See [`Limit::Zenith`].
    #[error(
        "the source is {:.2} deg from the zenith, beyond the {:.1} deg the machine is built for",
        zenith_rad.to_degrees(), max_rad.to_degrees()
    )]
    Zenith {
        /// Zenith angle, rad.
        zenith_rad: f64,
        /// The largest, rad.
        max_rad: f64,
    },
    /// See [`Limit::CableStatics`].
    #[error("no tension-only balance of the cabin")]
    CableStatics,
    /// See [`Limit::TensionLow`] and [`Limit::TensionHigh`].
    #[error("cable {cable} tension {tension_n:.0} N is outside the bound of {bound_n:.0} N")]
    Tension {
        /// The cable, 1–6.
        cable: u8,
        /// Its tension, N.
        tension_n: f64,
        /// The bound it crosses, N.
        bound_n: f64,
    },
    /// See [`Limit::CableClearance`].
    #[error(
        "cables {} and {} come within {:.0} mm of each other, under the {:.0} mm clearance",
        cables[0], cables[1], gap_m * 1e3, min_m * 1e3
    )]
    CableGap {
        /// The two cables, 1–6.
        cables: [u8; 2],
        /// The gap between their surfaces, m.
        gap_m: f64,
        /// The clearance, m.
        min_m: f64,
    },
    /// See [`Limit::CableClearance`].
    #[error(
        "cables {} and {} leave their shared point {:.1} deg apart, under {:.1} deg",
        cables[0], cables[1], angle_rad.to_degrees(), min_rad.to_degrees()
    )]
    SharedAngle {
        /// The two cables, 1–6.
        cables: [u8; 2],
        /// The angle between them, rad.
        angle_rad: f64,
        /// The smallest allowed, rad.
        min_rad: f64,
    },
    /// See [`Limit::CableShell`].
    #[error(
        "cable {cable} leaves the cabin {:.1} deg above its shell, under {:.1} deg",
        angle_rad.to_degrees(), min_rad.to_degrees()
    )]
    Shell {
        /// The cable, 1–6.
        cable: u8,
        /// Its angle above the shell's tangent plane, rad.
        angle_rad: f64,
        /// The smallest allowed, rad.
        min_rad: f64,
    },
    /// See [`Limit::TrackerRange`].
    #[error("the cabin is {range_m:.2} m from the tracker, beyond its rated {rated_m:.1} m")]
    TrackerRange {
        /// The distance, m.
        range_m: f64,
        /// The rated range, m.
        rated_m: f64,
    },
    /// See [`Limit::Stewart`].
    #[error("{0}")]
    Stewart(crate::stewart::StewartError),
}

/// Measures every limit at the planned `cabin` pose (cabin frame → global) with the
/// Stewart platform at `platform` (its pose in the cabin frame); `warm` starts the
/// statics from a neighbouring pose's. Never fails: what cannot be measured is NaN.
pub fn check_cabin_pose(
    cables: &CableRobot,
    stewart: &Stewart,
    limits: &WorkspaceLimits,
    cabin: &Pose,
    platform: &Pose,
    warm: Option<&SagStatics>,
) -> CabinPoseMargins {
    let feed_axis = (cabin * platform).rotation * nalgebra::Vector3::z();
    let zenith_rad = feed_axis.z.clamp(-1.0, 1.0).acos();
    let tracker_range_m = (cabin.translation.vector - limits.tracker_station_m.coords).norm();
    let stewart_check = stewart.check_pose(platform).map(|_| ());
    let nan_pair = ([0, 0], f64::NAN);
    let mut m = CabinPoseMargins {
        statics: None,
        zenith_rad,
        min_tension: (0, f64::NAN),
        max_tension: (0, f64::NAN),
        cable_gap: nan_pair,
        shared_angle: nan_pair,
        shell_angle: (0, f64::NAN),
        tracker_range_m,
        stewart: stewart_check,
    };
    let Ok(statics) = cables.sag_compensated(cabin, &Wrench::zeros(), warm) else {
        return m;
    };
    m.statics = Some(statics);
    let (lo, _) = statics.tensions_n.argmin();
    let (hi, _) = statics.anchor_tensions_n.argmax();
    m.min_tension = (lo as u8 + 1, statics.tensions_n[lo]);
    m.max_tension = (hi as u8 + 1, statics.anchor_tensions_n[hi]);

    let curves: [[Point3<f64>; CURVE_POINTS]; CABLES] =
        std::array::from_fn(|k| cables.cable_curve(k, cabin, &statics));
    let attachments = cables.attachment_points(cabin);
    let (mut gap, mut shared) = ((f64::INFINITY, [0, 0]), (f64::INFINITY, [0, 0]));
    for i in 0..CABLES {
        for j in i + 1..CABLES {
            let pair = [i as u8 + 1, j as u8 + 1];
            // Cables that share a point meet there by design: what matters is how
            // sharply they part.
            if (attachments[i] - attachments[j]).norm() < 1e-3 {
                let a = curves[i][1] - curves[i][0];
                let b = curves[j][1] - curves[j][0];
                let angle = a.cross(&b).norm().atan2(a.dot(&b));
                if angle.is_nan() || angle < shared.0 {
                    shared = (angle, pair);
                }
            } else {
                let (d, _, _) = polyline_distance(&curves[i], &curves[j]);
                let surface_gap = d - limits.cable_diameter_m;
                if surface_gap.is_nan() || surface_gap < gap.0 {
                    gap = (surface_gap, pair);
                }
            }
        }
    }
    m.cable_gap = (gap.1, gap.0);
    m.shared_angle = (shared.1, shared.0);

    // The shell: a sphere about the cabin frame's origin. Each cable's angle above the
    // tangent plane where it leaves; a later point inside the sphere makes it negative.
    let centre = Point3::from(cabin.translation.vector);
    let mut shell = (0u8, f64::INFINITY);
    for (k, curve) in curves.iter().enumerate() {
        let normal = (curve[0] - centre).normalize();
        let leaving = (curve[1] - curve[0]).normalize();
        let mut angle = normal.dot(&leaving).clamp(-1.0, 1.0).asin();
        let inside = curve[1..]
            .iter()
            .any(|p| (p - centre).norm() < limits.shell_radius_m - 1e-6);
        if inside {
            angle = -angle.abs().max(f64::MIN_POSITIVE);
        }
        if angle.is_nan() || angle < shell.1 {
            shell = (k as u8 + 1, angle);
        }
    }
    m.shell_angle = shell;
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::{Site, cabin_from_feed, feed_pose};
    use crate::stewart::StewartConfig;
    use nalgebra::{Unit, Vector3};

    fn at_zenith_angle(zenith_deg: f64, azimuth_deg: f64) -> Pose {
        let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
        let u = Unit::new_normalize(Vector3::new(z.sin() * a.cos(), z.sin() * a.sin(), z.cos()));
        let stewart = Stewart::new(&StewartConfig::default());
        let feed = feed_pose(&Site::fast_50m(), &u, &Vector3::y()).unwrap();
        cabin_from_feed(&feed, &stewart.home)
    }

    fn measure(cabin: &Pose) -> (CabinPoseMargins, WorkspaceLimits) {
        let stewart = Stewart::new(&StewartConfig::default());
        let limits = WorkspaceLimits::fifty_metre_model();
        let m = check_cabin_pose(
            &CableRobot::fifty_metre_model(),
            &stewart,
            &limits,
            cabin,
            &stewart.home,
            None,
        );
        (m, limits)
    }

    #[test]
    fn the_zenith_passes_every_limit_with_margin() {
        let (m, limits) = measure(&at_zenith_angle(0.0, 0.0));
        assert!(m.first_failure(&limits).is_none(), "{m:?}");
        for margin in m.margins(&limits) {
            assert!(margin.fraction > 0.0, "{margin:?}");
        }
        // The cabin floor at the zenith: 18.84 m − 0.63 m below the centre of curvature,
        // 5 m above the tracker's pillar.
        assert!(
            (m.tracker_range_m - (35.35 - 18.84 + 0.63 - 5.0)).abs() < 0.02,
            "{}",
            m.tracker_range_m
        );
        assert!(m.zenith_rad.abs() < 1e-9);
    }

    #[test]
    fn a_far_zenith_angle_is_refused_for_the_first_limit_it_crosses() {
        let (m, limits) = measure(&at_zenith_angle(45.0, 0.0));
        let (limit, failure) = m.first_failure(&limits).expect("45° is beyond the build");
        assert_eq!(limit, Limit::Zenith, "{failure}");
    }

    #[test]
    fn a_tracker_pillar_too_far_away_is_named() {
        let cabin = at_zenith_angle(0.0, 0.0);
        let stewart = Stewart::new(&StewartConfig::default());
        let limits = WorkspaceLimits {
            tracker_station_m: Point3::new(20.0, 0.0, 0.0),
            ..WorkspaceLimits::fifty_metre_model()
        };
        let m = check_cabin_pose(
            &CableRobot::fifty_metre_model(),
            &stewart,
            &limits,
            &cabin,
            &stewart.home,
            None,
        );
        assert!(matches!(
            m.first_failure(&limits),
            Some((Limit::TrackerRange, _))
        ));
    }
}
