//! Kinematics of a general 6-6 parallel manipulator: inverse kinematics, the analytic
//! Jacobian and forward kinematics by warm-started Newton iteration (paper §4).
//!
//! The same code serves the Stewart platform under the cabin and the suppositional
//! manipulator whose moving platform is the cabin (paper §3). A pose is the moving
//! platform's frame expressed in the base frame.

use nalgebra::{Matrix6, Point3, UnitQuaternion, Vector3, Vector6};

use crate::segments::segment_distance;
use crate::{Legs, Pose};

/// Why forward kinematics gave no pose.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// Newton's iteration hit its cap with the worst leg residual (m) still above
    /// tolerance.
    #[error(
        "forward kinematics did not converge in {iterations} iterations (residual {residual_m:e} m)"
    )]
    NotConverged {
        /// Iterations performed.
        iterations: u32,
        /// Largest |L_desired − L(P)| at the last iterate, m.
        residual_m: f64,
    },
    /// The Jacobian's LU pivots were too small relative to each other: the pose is at
    /// or near a singularity and the step would be meaningless.
    #[error("Jacobian is near-singular (pivot ratio {pivot_ratio:e})")]
    Singular {
        /// Smallest over largest |pivot| of the LU factorisation.
        pivot_ratio: f64,
    },
    /// A leg length or the starting pose was NaN or infinite.
    #[error("non-finite input to forward kinematics")]
    NonFinite,
}

/// Joint positions of a 6-6 manipulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HexapodGeometry {
    /// Base joint of each leg, m, in the base frame.
    pub base: [Point3<f64>; 6],
    /// Moving-platform joint of each leg, m, in the platform frame.
    pub platform: [Point3<f64>; 6],
}

/// A point on a circle of `radius` m in the plane z = `z` m, at `angle` rad from +x.
fn on_circle(radius: f64, angle: f64, z: f64) -> Point3<f64> {
    Point3::new(radius * angle.cos(), radius * angle.sin(), z)
}

/// Which platform joint each leg of a base pair goes to, in the family the paper's text
/// allows (§2): base joints in three pairs, platform joints in three pairs, the layout
/// symmetric under turns of 120° and mirrored about each base pair's centre line (so
/// that six identical actuators have one home length).
///
/// The leg from a base pair's *first* joint (at `c − spread/2`, `c` the pair's centre)
/// goes to the named joint of the named platform pair; the leg from its second joint
/// goes to the mirror image of that joint about the line at `c`. Platform pairs are
/// either *facing* the base pairs (centred at `c`, `c ± 120°`) or *between* them
/// (centred at `c ± 60°`, `c + 180°`); their *first* joint is the one at
/// `centre − spread/2`. Every layout of the family puts the two legs of a pair in one
/// plane, so they either cross (their axes intersect) or form a trapezoid; the
/// clearance over the task space decides which can be built (`docs/CONTROL.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pairing {
    /// To the first joint of the facing pair: the legs of a pair converge in a V.
    FacingFirst,
    /// To the second joint of the facing pair: the legs of a pair cross.
    FacingSecond,
    /// To the first joint of the facing pair 120° on.
    FacingNextFirst,
    /// To the second joint of the facing pair 120° on.
    FacingNextSecond,
    /// To the first joint of the facing pair 120° back.
    FacingPreviousFirst,
    /// To the second joint of the facing pair 120° back.
    FacingPreviousSecond,
    /// To the first joint of the pair 60° on.
    BetweenNextFirst,
    /// To the second joint of the pair 60° on.
    BetweenNextSecond,
    /// To the first joint of the pair 60° back.
    BetweenPreviousFirst,
    /// To the second joint of the pair 60° back.
    BetweenPreviousSecond,
    /// To the first joint of the pair opposite (180° on).
    BetweenOppositeFirst,
    /// To the second joint of the pair opposite.
    BetweenOppositeSecond,
}

impl Pairing {
    /// Every pairing of the family, in the order of the comparison table.
    pub const ALL: [Pairing; 12] = [
        Pairing::FacingFirst,
        Pairing::FacingSecond,
        Pairing::FacingNextFirst,
        Pairing::FacingNextSecond,
        Pairing::FacingPreviousFirst,
        Pairing::FacingPreviousSecond,
        Pairing::BetweenNextFirst,
        Pairing::BetweenNextSecond,
        Pairing::BetweenPreviousFirst,
        Pairing::BetweenPreviousSecond,
        Pairing::BetweenOppositeFirst,
        Pairing::BetweenOppositeSecond,
    ];

    /// The name used in profiles and reports, e.g. `facing-first`.
    pub fn name(self) -> &'static str {
        match self {
            Pairing::FacingFirst => "facing-first",
            Pairing::FacingSecond => "facing-second",
            Pairing::FacingNextFirst => "facing-next-first",
            Pairing::FacingNextSecond => "facing-next-second",
            Pairing::FacingPreviousFirst => "facing-previous-first",
            Pairing::FacingPreviousSecond => "facing-previous-second",
            Pairing::BetweenNextFirst => "between-next-first",
            Pairing::BetweenNextSecond => "between-next-second",
            Pairing::BetweenPreviousFirst => "between-previous-first",
            Pairing::BetweenPreviousSecond => "between-previous-second",
            Pairing::BetweenOppositeFirst => "between-opposite-first",
            Pairing::BetweenOppositeSecond => "between-opposite-second",
        }
    }

    /// The pairing called `name` ([`Pairing::name`]), if there is one.
    pub fn from_name(name: &str) -> Option<Pairing> {
        Pairing::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Where the first base joint's platform pair is centred, relative to its base
    /// pair's centre, in units of 60°.
    fn platform_pair_sixths(self) -> i32 {
        match self {
            Pairing::FacingFirst | Pairing::FacingSecond => 0,
            Pairing::FacingNextFirst | Pairing::FacingNextSecond => 2,
            Pairing::FacingPreviousFirst | Pairing::FacingPreviousSecond => -2,
            Pairing::BetweenNextFirst | Pairing::BetweenNextSecond => 1,
            Pairing::BetweenPreviousFirst | Pairing::BetweenPreviousSecond => -1,
            Pairing::BetweenOppositeFirst | Pairing::BetweenOppositeSecond => 3,
        }
    }

    /// Whether the first base joint goes to its platform pair's first joint.
    fn to_first_joint(self) -> bool {
        matches!(
            self,
            Pairing::FacingFirst
                | Pairing::FacingNextFirst
                | Pairing::FacingPreviousFirst
                | Pairing::BetweenNextFirst
                | Pairing::BetweenPreviousFirst
                | Pairing::BetweenOppositeFirst
        )
    }
}

impl std::fmt::Display for Pairing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl HexapodGeometry {
    /// A layout of the paired family ([`Pairing`]): base joints in three pairs centred
    /// at `base_pair_centre_rad + k·120°`, `base_pair_spread_rad` apart within a pair;
    /// platform joints in three pairs `platform_pair_spread_rad` apart, placed and
    /// joined as `pairing` says. Leg 2k+1 is the base joint at `c_k − spread/2`, leg
    /// 2k+2 the one at `c_k + spread/2`. All joints lie in their frame's z = 0 plane.
    pub fn paired(
        base_radius_m: f64,
        base_pair_centre_rad: f64,
        base_pair_spread_rad: f64,
        platform_radius_m: f64,
        platform_pair_spread_rad: f64,
        pairing: Pairing,
    ) -> Self {
        let third = std::f64::consts::TAU / 3.0;
        let sixth = third / 2.0;
        let offset = f64::from(pairing.platform_pair_sixths()) * sixth;
        let joint = if pairing.to_first_joint() {
            -platform_pair_spread_rad / 2.0
        } else {
            platform_pair_spread_rad / 2.0
        };
        let mut base = [Point3::origin(); 6];
        let mut platform = [Point3::origin(); 6];
        for pair in 0..3 {
            let c = base_pair_centre_rad + pair as f64 * third;
            let (first, second) = (2 * pair, 2 * pair + 1);
            base[first] = on_circle(base_radius_m, c - base_pair_spread_rad / 2.0, 0.0);
            base[second] = on_circle(base_radius_m, c + base_pair_spread_rad / 2.0, 0.0);
            // The second leg is the first's mirror image about the line at `c`.
            platform[first] = on_circle(platform_radius_m, c + offset + joint, 0.0);
            platform[second] = on_circle(platform_radius_m, c - offset - joint, 0.0);
        }
        HexapodGeometry { base, platform }
    }

    /// The crossed layout ([`Pairing::BetweenNextFirst`]): each base joint to the
    /// nearer joint of the platform pair on the far side of its own pair. The two legs
    /// of a pair intersect, so no machine can be built this way; it serves the
    /// suppositional manipulator of the predictor, whose legs exist only in the
    /// computation, where it is well conditioned.
    pub fn crossed_pairs(
        base_radius_m: f64,
        base_pair_centre_rad: f64,
        base_pair_spread_rad: f64,
        platform_radius_m: f64,
        platform_pair_spread_rad: f64,
    ) -> Self {
        Self::paired(
            base_radius_m,
            base_pair_centre_rad,
            base_pair_spread_rad,
            platform_radius_m,
            platform_pair_spread_rad,
            Pairing::BetweenNextFirst,
        )
    }

    /// Leg lengths at `pose` (platform frame → base frame), m.
    pub fn inverse(&self, pose: &Pose) -> Legs {
        Legs::from_fn(|i, _| (pose * self.platform[i] - self.base[i]).norm())
    }

    /// Leg lengths and the analytic Jacobian at `pose`. Row i is
    /// [n_iᵀ, (R·p_i × n_i)ᵀ] for the twist (v, ω) of the platform in the base frame,
    /// n_i the unit vector along leg i (paper Eq. 10, L̇ = J·Ṗ).
    pub fn inverse_with_jacobian(&self, pose: &Pose) -> (Legs, Matrix6<f64>) {
        let mut lengths = Legs::zeros();
        let mut jacobian = Matrix6::zeros();
        for i in 0..6 {
            let arm = pose.rotation * self.platform[i].coords;
            let leg = pose.translation.vector + arm - self.base[i].coords;
            let length = leg.norm();
            let n = leg / length;
            let m = arm.cross(&n);
            lengths[i] = length;
            jacobian
                .fixed_view_mut::<1, 6>(i, 0)
                .copy_from_slice(&[n.x, n.y, n.z, m.x, m.y, m.z]);
        }
        (lengths, jacobian)
    }

    /// Each leg's axis at `pose`, base joint to platform joint, in the base frame, m.
    pub fn leg_axes(&self, pose: &Pose) -> [(Point3<f64>, Point3<f64>); 6] {
        std::array::from_fn(|i| (self.base[i], pose * self.platform[i]))
    }

    /// The two legs whose axes come closest at `pose`, and how close, m: the smallest
    /// distance between any two of the six joint-to-joint segments.
    pub fn closest_legs(&self, pose: &Pose) -> LegApproach {
        let axes = self.leg_axes(pose);
        let mut closest = LegApproach {
            legs: [1, 2],
            distance_m: f64::INFINITY,
        };
        for i in 0..6 {
            for j in i + 1..6 {
                let d = segment_distance(axes[i], axes[j]);
                // A NaN wins, so a broken pose is never "clear".
                if d.is_nan() || d < closest.distance_m {
                    closest = LegApproach {
                        legs: [i as u8 + 1, j as u8 + 1],
                        distance_m: d,
                    };
                }
            }
        }
        closest
    }

    /// Condition number of the Jacobian at `pose`, with the rotational columns scaled by
    /// `length_scale_m` so that translations and rotations are comparable (dimensionless).
    /// Uses an SVD: for design checks, not for the real-time tick.
    pub fn condition_number(&self, pose: &Pose, length_scale_m: f64) -> f64 {
        let (_, mut j) = self.inverse_with_jacobian(pose);
        for col in 3..6 {
            j.column_mut(col).scale_mut(1.0 / length_scale_m);
        }
        let sv = j.singular_values();
        sv.max() / sv.min()
    }
}

/// Where two leg axes come closest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegApproach {
    /// The two legs, 1–6, the lower number first.
    pub legs: [u8; 2],
    /// The distance between their axes, m (NaN for a non-finite pose).
    pub distance_m: f64,
}

/// Settings of the forward-kinematics Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Converged when every |L_desired − L(P)| is below this, m.
    pub tolerance_m: f64,
    /// Iteration cap; reaching it is reported as [`KinematicsError::NotConverged`].
    pub max_iterations: u32,
    /// Smallest acceptable ratio of smallest to largest LU pivot (dimensionless).
    pub min_pivot_ratio: f64,
}

impl Default for NewtonSettings {
    /// 1e-11 m (far below the 0.6 µm encoder count), 12 iterations (3 suffice warm),
    /// pivot ratio 1e-6.
    fn default() -> Self {
        NewtonSettings {
            tolerance_m: 1e-11,
            max_iterations: 12,
            min_pivot_ratio: 1e-6,
        }
    }
}

/// A successful forward solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardSolution {
    /// The platform pose, base frame.
    pub pose: Pose,
    /// Newton iterations used (0 when the start was already a solution).
    pub iterations: u32,
}

impl HexapodGeometry {
    /// Forward kinematics: the pose whose leg lengths are `lengths`, by Newton's method
    /// from `start` (paper §4 with its sign corrected: P ← P + J⁻¹·(L_desired − L(P))).
    /// Orientation is updated multiplicatively, R ← exp(Δω)·R, so there is no
    /// Euler-angle singularity and convergence stays quadratic.
    pub fn forward(
        &self,
        lengths: &Legs,
        start: &Pose,
        settings: &NewtonSettings,
    ) -> Result<ForwardSolution, KinematicsError> {
        if !lengths.iter().all(|l| l.is_finite())
            || !start.translation.vector.iter().all(|v| v.is_finite())
            || !start.rotation.coords.iter().all(|v| v.is_finite())
        {
            return Err(KinematicsError::NonFinite);
        }
        let mut pose = *start;
        let mut iterations = 0;
        loop {
            let (current, jacobian) = self.inverse_with_jacobian(&pose);
            let residual = lengths - current;
            let worst = residual.amax();
            if worst < settings.tolerance_m {
                return Ok(ForwardSolution { pose, iterations });
            }
            if iterations >= settings.max_iterations || !worst.is_finite() {
                return Err(KinematicsError::NotConverged {
                    iterations,
                    residual_m: worst,
                });
            }
            let lu = jacobian.lu();
            let u = lu.u();
            let pivots = u.diagonal().abs();
            let pivot_ratio = pivots.min() / pivots.max();
            // A NaN ratio (a NaN in the Jacobian) must also stop the iteration.
            if pivot_ratio.is_nan() || pivot_ratio < settings.min_pivot_ratio {
                return Err(KinematicsError::Singular { pivot_ratio });
            }
            let step: Vector6<f64> = match lu.solve(&residual) {
                Some(s) => s,
                None => return Err(KinematicsError::Singular { pivot_ratio: 0.0 }),
            };
            pose.translation.vector += step.fixed_rows::<3>(0);
            let spin = UnitQuaternion::from_scaled_axis(Vector3::from(step.fixed_rows::<3>(3)));
            pose.rotation = spin * pose.rotation;
            pose.rotation.renormalize_fast();
            iterations += 1;
        }
    }
}
