//! The Stewart platform under the cabin: its geometry, home, stroke and task space.
//!
//! The cabin frame has its origin at the centre of the base-joint plane (the cabin
//! floor), z up; the feed-platform frame has its origin at the centre of the platform
//! joints, z along the feed axis. Poses here are the feed platform in the cabin frame.

use nalgebra::{Point3, Vector3};

use crate::hexapod::{ForwardSolution, HexapodGeometry, KinematicsError, NewtonSettings};
use crate::{Legs, Pose};

/// Dimensions of the Stewart platform. Defaults are the field model (DESIGN.md §1).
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
    /// Height of the platform centre at home, cabin frame, m (negative: below).
    pub home_z_m: f64,
    /// Usable stroke of each actuator, m; home is at mid-stroke.
    pub stroke_m: f64,
    /// Radius of the task-space sphere about home, m.
    pub workspace_radius_m: f64,
}

impl Default for StewartConfig {
    /// Ø 720 mm base circle with pairs 87° apart, Ø 280 mm platform circle with pairs
    /// 31° apart, home 630 mm below the base, 254 mm stroke, 75 mm task space.
    fn default() -> Self {
        StewartConfig {
            base_radius_m: 0.36,
            base_pair_spread_rad: 87f64.to_radians(),
            platform_radius_m: 0.14,
            platform_pair_spread_rad: 31f64.to_radians(),
            home_z_m: -0.63,
            stroke_m: 0.254,
            workspace_radius_m: 0.075,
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
    /// Forward kinematics failed.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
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
    /// Forward-kinematics iteration settings.
    pub newton: NewtonSettings,
}

impl Stewart {
    /// Builds the model from its dimensions.
    pub fn new(config: &StewartConfig) -> Self {
        let geometry = HexapodGeometry::crossed_pairs(
            config.base_radius_m,
            0.0,
            config.base_pair_spread_rad,
            config.platform_radius_m,
            config.platform_pair_spread_rad,
        );
        let home = Pose::translation(0.0, 0.0, config.home_z_m);
        let home_length_m = geometry.inverse(&home).mean();
        Stewart {
            geometry,
            home,
            home_length_m,
            min_length_m: home_length_m - config.stroke_m / 2.0,
            max_length_m: home_length_m + config.stroke_m / 2.0,
            workspace_radius_m: config.workspace_radius_m,
            newton: NewtonSettings::default(),
        }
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

    /// Inverse kinematics with the task-space and stroke checks: the leg lengths that
    /// put the platform at `pose` (cabin frame), m.
    pub fn legs_for(&self, pose: &Pose) -> Result<Legs, StewartError> {
        let distance_m = self.distance_from_home_m(pose);
        if distance_m.is_nan() || distance_m > self.workspace_radius_m {
            return Err(StewartError::OutsideWorkspace { distance_m });
        }
        let lengths = self.geometry.inverse(pose);
        self.check_stroke(&lengths)?;
        Ok(lengths)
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
