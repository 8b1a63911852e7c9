//! The Stewart platform under the cabin: its geometry, home, stroke, task space, and
//! what makes it buildable — the clearance between the legs and the angles of their
//! joints.
//!
//! The cabin frame has its origin at the centre of the base-joint plane (the cabin
//! floor), z up; the feed-platform frame has its origin at the centre of the platform
//! joints, z along the feed axis. Poses here are the feed platform in the cabin frame.
//!
//! A pose is acceptable when the platform centre is inside the task-space sphere,
//! every leg inside the stroke, the axes of any two legs at least one actuator body
//! diameter plus the minimum clearance apart ([`StewartConfig::leg_diameter_m`],
//! [`StewartConfig::min_clearance_m`]), and every joint inside its angle. A joint's
//! angle is measured from the leg's direction at home in the body that carries it
//! (the cabin for a universal joint, the platform for a spherical one): a joint is
//! mounted centred on the home leg.

use nalgebra::{Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::hexapod::{
    ForwardSolution, HexapodGeometry, KinematicsError, LegApproach, NewtonSettings, Pairing,
};
use crate::{Legs, Pose};

/// Dimensions of the Stewart platform. Defaults are the field model (paper §2;
/// `docs/CONTROL.md` for the pairing and the buildability limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StewartConfig {
    /// Radius of the base (universal) joint circle, m.
    pub base_radius_m: f64,
    /// Angle between the two base joints of a pair, rad.
    pub base_pair_spread_rad: f64,
    /// Radius of the platform (spherical) joint circle, m.
    pub platform_radius_m: f64,
    /// Angle between the two platform joints of a pair, rad.
    pub platform_pair_spread_rad: f64,
    /// Which platform joint each leg goes to.
    pub pairing: Pairing,
    /// Height of the platform centre at home, cabin frame, m (negative: below).
    pub home_z_m: f64,
    /// Usable stroke of each actuator, m; home is at mid-stroke.
    pub stroke_m: f64,
    /// Radius of the task-space sphere about home, m.
    pub workspace_radius_m: f64,
    /// The tilt the platform must reach about any axis anywhere in the task sphere,
    /// rad: the layout is refused when some such pose fails a limit.
    pub task_tilt_rad: f64,
    /// Diameter of the cylinder that encloses an actuator, m: two leg axes closer than
    /// this mean touching bodies.
    pub leg_diameter_m: f64,
    /// The gap required between two actuator bodies, m.
    pub min_clearance_m: f64,
    /// Largest angle of a universal joint (cabin side) from its home position, rad.
    pub universal_joint_limit_rad: f64,
    /// Largest angle of a spherical joint (platform side) from its home position, rad.
    pub spherical_joint_limit_rad: f64,
}

impl Default for StewartConfig {
    /// The field model (paper §2): Ø 720 mm base circle with pairs 87° apart, Ø 280 mm
    /// platform circle with pairs 31° apart, joined in V legs ([`Pairing::FacingFirst`],
    /// chosen in `docs/CONTROL.md`), home 630 mm below the base, 254 mm stroke, 75 mm
    /// task space with 5° of tilt (six times the cabin's 0.8° pitch error the paper
    /// measured). The actuator's body is taken as a 60 mm cylinder over the whole leg
    /// (the TN-BK23's NEMA 23 motor frame is 57 mm across flats; an assumption, not a
    /// data-sheet figure, and conservative where the legs come closest, at the
    /// platform end, where the rod is thinner), with 5 mm of clearance between bodies
    /// for machining and joint play; joint limits of 30° for the universal and 25° for
    /// the spherical joints are assumed catalogue values.
    fn default() -> Self {
        StewartConfig {
            base_radius_m: 0.36,
            base_pair_spread_rad: 87f64.to_radians(),
            platform_radius_m: 0.14,
            platform_pair_spread_rad: 31f64.to_radians(),
            pairing: Pairing::FacingFirst,
            home_z_m: -0.63,
            stroke_m: 0.254,
            workspace_radius_m: 0.075,
            task_tilt_rad: 5f64.to_radians(),
            leg_diameter_m: 0.060,
            min_clearance_m: 0.005,
            universal_joint_limit_rad: 30f64.to_radians(),
            spherical_joint_limit_rad: 25f64.to_radians(),
        }
    }
}

/// Why a platform pose or leg set is not acceptable.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StewartError {
    /// The platform centre is farther than the task-space radius from home.
    #[error("platform is {distance_m:.4} m from home, outside the task space")]
    OutsideWorkspace {
        /// Distance of the platform centre from home, m.
        distance_m: f64,
    },
    /// A leg length is outside the actuator stroke.
    #[error("leg {leg} length {length_m:.4} m is outside the stroke")]
    Stroke {
        /// Leg number, 1–6.
        leg: usize,
        /// The offending length, m.
        length_m: f64,
    },
    /// Two legs' bodies come closer than the clearance allows.
    #[error(
        "legs {} and {} have {:.1} mm between their bodies, under the {:.1} mm clearance",
        legs[0], legs[1], gap_m * 1e3, min_gap_m * 1e3
    )]
    Clearance {
        /// The two legs, 1–6.
        legs: [u8; 2],
        /// Distance between their axes less the body diameter, m (negative: overlap).
        gap_m: f64,
        /// The clearance required, m.
        min_gap_m: f64,
    },
    /// A joint is turned beyond its limit.
    #[error(
        "leg {leg} {joint} joint at {:.1} deg, beyond its {:.1} deg",
        angle_rad.to_degrees(), limit_rad.to_degrees()
    )]
    JointAngle {
        /// The leg, 1–6.
        leg: u8,
        /// Which of its joints.
        joint: Joint,
        /// Its angle from home, rad.
        angle_rad: f64,
        /// Its limit, rad.
        limit_rad: f64,
    },
    /// Forward kinematics failed.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}

/// One of a leg's two joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Joint {
    /// The universal joint on the cabin.
    Universal,
    /// The spherical joint on the feed platform.
    Spherical,
}

impl Joint {
    /// `universal` or `spherical`.
    pub fn name(self) -> &'static str {
        match self {
            Joint::Universal => "universal",
            Joint::Spherical => "spherical",
        }
    }
}

impl std::fmt::Display for Joint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How far a pose is from the buildability limits: the closest legs and the most
/// turned joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMargins {
    /// The two legs whose axes come closest, and their distance.
    pub closest: LegApproach,
    /// Distance between those axes less the body diameter, m.
    pub gap_m: f64,
    /// The most turned universal joint: its leg (1–6) and angle, rad.
    pub universal: (u8, f64),
    /// The most turned spherical joint: its leg (1–6) and angle, rad.
    pub spherical: (u8, f64),
}

/// The Stewart platform model: geometry plus the limits that make a pose acceptable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stewart {
    /// Joint positions (base = cabin frame, platform = feed-platform frame).
    pub geometry: HexapodGeometry,
    /// Feed platform in the cabin frame at home.
    pub home: Pose,
    /// Leg length at home, m (the same for all six legs by symmetry).
    pub home_length_m: f64,
    /// Shortest allowed leg, m.
    pub min_length_m: f64,
    /// Longest allowed leg, m.
    pub max_length_m: f64,
    /// Task-space radius about home, m.
    pub workspace_radius_m: f64,
    /// The tilt required anywhere in the task sphere, rad.
    pub task_tilt_rad: f64,
    /// The pairing the geometry was built with.
    pub pairing: Pairing,
    /// Actuator body diameter, m.
    pub leg_diameter_m: f64,
    /// Gap required between two bodies, m.
    pub min_clearance_m: f64,
    /// Universal joint limit, rad.
    pub universal_joint_limit_rad: f64,
    /// Spherical joint limit, rad.
    pub spherical_joint_limit_rad: f64,
    /// Each leg's direction at home, cabin frame (base joint towards platform joint).
    pub base_neutral: [Unit<Vector3<f64>>; 6],
    /// Each leg's direction at home, platform frame (platform joint towards base joint).
    pub platform_neutral: [Unit<Vector3<f64>>; 6],
    /// Forward-kinematics iteration settings.
    pub newton: NewtonSettings,
}

impl Stewart {
    /// Builds the model from its dimensions.
    pub fn new(config: &StewartConfig) -> Self {
        let geometry = HexapodGeometry::paired(
            config.base_radius_m,
            0.0,
            config.base_pair_spread_rad,
            config.platform_radius_m,
            config.platform_pair_spread_rad,
            config.pairing,
        );
        let home = Pose::translation(0.0, 0.0, config.home_z_m);
        let home_length_m = geometry.inverse(&home).mean();
        let axes = geometry.leg_axes(&home);
        Stewart {
            geometry,
            home,
            home_length_m,
            min_length_m: home_length_m - config.stroke_m / 2.0,
            max_length_m: home_length_m + config.stroke_m / 2.0,
            workspace_radius_m: config.workspace_radius_m,
            task_tilt_rad: config.task_tilt_rad,
            pairing: config.pairing,
            leg_diameter_m: config.leg_diameter_m,
            min_clearance_m: config.min_clearance_m,
            universal_joint_limit_rad: config.universal_joint_limit_rad,
            spherical_joint_limit_rad: config.spherical_joint_limit_rad,
            base_neutral: axes.map(|(b, p)| Unit::new_normalize(p - b)),
            platform_neutral: std::array::from_fn(|i| {
                Unit::new_normalize(home.inverse_transform_vector(&(axes[i].0 - axes[i].1)))
            }),
            newton: NewtonSettings::default(),
        }
    }

    /// The closest legs and the most turned joints at `pose` (cabin frame). Computes
    /// 15 segment distances: cheap enough for every tick.
    pub fn margins(&self, pose: &Pose) -> PoseMargins {
        let closest = self.geometry.closest_legs(pose);
        let axes = self.geometry.leg_axes(pose);
        // The most turned joint of each kind is the one whose leg has the smallest
        // cosine to its home direction; only its angle is computed (atan2, accurate near
        // 0), which keeps eleven of the twelve trigonometric calls out of the tick.
        let (mut universal, mut spherical) = ((0, f64::INFINITY), (0, f64::INFINITY));
        for (i, (b, p)) in axes.iter().enumerate() {
            let along = p - b;
            let length = along.norm();
            let u = along.dot(&self.base_neutral[i]) / length;
            let s = pose
                .inverse_transform_vector(&-along)
                .dot(&self.platform_neutral[i])
                / length;
            // A NaN counts as the worst.
            if u.is_nan() || u < universal.1 {
                universal = (i, u);
            }
            if s.is_nan() || s < spherical.1 {
                spherical = (i, s);
            }
        }
        let (iu, is) = (universal.0, spherical.0);
        let (bu, pu) = axes[iu];
        let (bs, ps) = axes[is];
        PoseMargins {
            closest,
            gap_m: closest.distance_m - self.leg_diameter_m,
            universal: (
                iu as u8 + 1,
                angle_between(&(pu - bu), &self.base_neutral[iu]),
            ),
            spherical: (
                is as u8 + 1,
                angle_between(
                    &pose.inverse_transform_vector(&(bs - ps)),
                    &self.platform_neutral[is],
                ),
            ),
        }
    }

    /// Checks the clearance and the joint angles at `pose`; gives the margins when
    /// both hold.
    pub fn check_buildable(&self, pose: &Pose) -> Result<PoseMargins, StewartError> {
        let m = self.margins(pose);
        if m.gap_m.is_nan() || m.gap_m < self.min_clearance_m {
            return Err(StewartError::Clearance {
                legs: m.closest.legs,
                gap_m: m.gap_m,
                min_gap_m: self.min_clearance_m,
            });
        }
        for (joint, (leg, angle_rad), limit_rad) in [
            (
                Joint::Universal,
                m.universal,
                self.universal_joint_limit_rad,
            ),
            (
                Joint::Spherical,
                m.spherical,
                self.spherical_joint_limit_rad,
            ),
        ] {
            if angle_rad.is_nan() || angle_rad > limit_rad {
                return Err(StewartError::JointAngle {
                    leg,
                    joint,
                    angle_rad,
                    limit_rad,
                });
            }
        }
        Ok(m)
    }

    /// Every limit at `pose`: task space, stroke, clearance, joint angles. Gives the
    /// leg lengths and the margins.
    pub fn check_pose(&self, pose: &Pose) -> Result<(Legs, PoseMargins), StewartError> {
        let distance_m = self.distance_from_home_m(pose);
        if distance_m.is_nan() || distance_m > self.workspace_radius_m {
            return Err(StewartError::OutsideWorkspace { distance_m });
        }
        let lengths = self.geometry.inverse(pose);
        self.check_stroke(&lengths)?;
        let margins = self.check_buildable(pose)?;
        Ok((lengths, margins))
    }

    /// The poses that stand for the whole task space: the platform centre at home and
    /// on spheres of half and the full task-space radius in 26 directions (a cube's
    /// face centres, edge midpoints and corners), each untilted and tilted by
    /// [`Stewart::task_tilt_rad`] about the same 26 directions; 53 × 27 = 1 431 poses.
    /// For design checks: it allocates.
    pub fn task_space_samples(&self) -> Vec<Pose> {
        let directions = cube_directions();
        let mut centres = vec![Vector3::zeros()];
        for f in [0.5, 1.0] {
            centres.extend(directions.iter().map(|d| d * (f * self.workspace_radius_m)));
        }
        let mut tilts = vec![Vector3::zeros()];
        tilts.extend(directions.iter().map(|d| d * self.task_tilt_rad));
        let mut poses = Vec::with_capacity(centres.len() * tilts.len());
        for c in &centres {
            for tilt in &tilts {
                poses.push(Pose::from_parts(
                    Translation3::from(self.home.translation.vector + c),
                    UnitQuaternion::from_scaled_axis(*tilt),
                ));
            }
        }
        poses
    }

    /// Checks stroke, clearance and joint angles at every pose of
    /// [`Stewart::task_space_samples`] and gives the smallest margins met. A layout that
    /// fails here cannot be built for its task space.
    pub fn check_task_space(&self) -> Result<TaskSpaceMargins, StewartError> {
        let mut worst = TaskSpaceMargins {
            min_gap_m: f64::INFINITY,
            max_universal_rad: 0.0,
            max_spherical_rad: 0.0,
            max_stroke_used: 0.0,
        };
        let half_stroke = (self.max_length_m - self.min_length_m) / 2.0;
        for pose in &self.task_space_samples() {
            let lengths = self.geometry.inverse(pose);
            self.check_stroke(&lengths)?;
            let m = self.check_buildable(pose)?;
            worst.min_gap_m = worst.min_gap_m.min(m.gap_m);
            worst.max_universal_rad = worst.max_universal_rad.max(m.universal.1);
            worst.max_spherical_rad = worst.max_spherical_rad.max(m.spherical.1);
            let used = (lengths.add_scalar(-self.home_length_m)).amax() / half_stroke;
            worst.max_stroke_used = worst.max_stroke_used.max(used);
        }
        Ok(worst)
    }

    /// Distance of the platform centre at `pose` from home, m.
    pub fn distance_from_home_m(&self, pose: &Pose) -> f64 {
        (pose.translation.vector - self.home.translation.vector).norm()
    }

    /// Checks that every leg length is inside the stroke.
    pub fn check_stroke(&self, lengths: &Legs) -> Result<(), StewartError> {
        for (i, &l) in lengths.iter().enumerate() {
            if !(l >= self.min_length_m && l <= self.max_length_m) {
                return Err(StewartError::Stroke {
                    leg: i + 1,
                    length_m: l,
                });
            }
        }
        Ok(())
    }

    /// Inverse kinematics with every check of [`Stewart::check_pose`]: the leg lengths
    /// that put the platform at `pose` (cabin frame), m.
    pub fn legs_for(&self, pose: &Pose) -> Result<Legs, StewartError> {
        self.check_pose(pose).map(|(lengths, _)| lengths)
    }

    /// Forward kinematics from measured leg lengths, warm-started at `start` (use the
    /// previous solution, or home when there is none). Refuses lengths outside the
    /// stroke and a solution outside the task space.
    pub fn forward(&self, lengths: &Legs, start: &Pose) -> Result<ForwardSolution, StewartError> {
        self.check_stroke(lengths)?;
        let solution = self.geometry.forward(lengths, start, &self.newton)?;
        let distance_m = self.distance_from_home_m(&solution.pose);
        if distance_m.is_nan() || distance_m > self.workspace_radius_m {
            return Err(StewartError::OutsideWorkspace { distance_m });
        }
        Ok(solution)
    }

    /// The feed platform's centre in the cabin frame at home, m.
    pub fn home_point(&self) -> Point3<f64> {
        Point3::from(self.home.translation.vector)
    }

    /// The feed axis direction at home, cabin frame.
    pub fn home_axis(&self) -> Vector3<f64> {
        self.home.rotation * Vector3::z()
    }
}

/// The smallest margins met over the task space ([`Stewart::check_task_space`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpaceMargins {
    /// Smallest gap between two actuator bodies, m.
    pub min_gap_m: f64,
    /// Largest universal joint angle, rad.
    pub max_universal_rad: f64,
    /// Largest spherical joint angle, rad.
    pub max_spherical_rad: f64,
    /// Largest |leg − home leg| as a fraction of the half stroke.
    pub max_stroke_used: f64,
}

/// The angle between `v` and `axis`, rad, accurate near 0 (atan2 of the cross and dot
/// products, not acos).
fn angle_between(v: &Vector3<f64>, axis: &Unit<Vector3<f64>>) -> f64 {
    v.cross(axis).norm().atan2(v.dot(axis))
}

/// The 26 unit directions from a cube's centre to its face centres, edge midpoints and
/// corners.
fn cube_directions() -> [Vector3<f64>; 26] {
    let mut out = [Vector3::zeros(); 26];
    let mut n = 0;
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    out[n] = Vector3::new(f64::from(x), f64::from(y), f64::from(z)).normalize();
                    n += 1;
                }
            }
        }
    }
    out
}
