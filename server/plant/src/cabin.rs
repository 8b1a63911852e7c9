//! The cabin as a rigid body carrying the Stewart platform: mass properties and the
//! fixed-step integrator.
//!
//! The platform's relative motion is prescribed by its legs (they are position servos
//! some 10⁴ times stiffer than the cables), so the cabin and platform move as one rigid
//! composite at the platform's current pose, plus the forcing of the platform's
//! acceleration relative to the cabin: `M·a_c = F − m_p·a_rel` for the composite centre
//! of mass and `I_c·α + ω × I_c·ω = M_c − (r_p − c) × m_p·a_rel − I_p·α_rel` about it.
//! Coriolis terms `2ω × v_rel` are left out: the cabin turns at milliradians per second
//! and the platform moves at millimetres per second, so they are ~10⁻⁵ m/s².
//!
//! Integration is velocity Verlet (kick–drift–kick) with the rotation drifted by the
//! quaternion exponential of the half-step body rate: second order, symplectic for the
//! translation, one force evaluation per step.

use feedtrack_control::Pose;
use feedtrack_control::cable_robot::Wrench;
use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};

/// Mass, centre of mass and inertia about it, in one body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MassProperties {
    pub(crate) mass_kg: f64,
    pub(crate) centre_m: Point3<f64>,
    pub(crate) inertia_kg_m2: Matrix3<f64>,
}

impl MassProperties {
    pub(crate) fn point(mass_kg: f64, at: Point3<f64>) -> Self {
        MassProperties {
            mass_kg,
            centre_m: at,
            inertia_kg_m2: Matrix3::zeros(),
        }
    }

    /// The same body seen from a frame in which its own frame sits at `pose`.
    pub(crate) fn transformed(&self, pose: &Pose) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        MassProperties {
            mass_kg: self.mass_kg,
            centre_m: pose * self.centre_m,
            inertia_kg_m2: r.matrix() * self.inertia_kg_m2 * r.matrix().transpose(),
        }
    }

    /// Two bodies as one (parallel-axis theorem).
    pub(crate) fn combined(&self, other: &Self) -> Self {
        let m = self.mass_kg + other.mass_kg;
        let c = Point3::from(
            (self.centre_m.coords * self.mass_kg + other.centre_m.coords * other.mass_kg) / m,
        );
        let shifted = |b: &Self| {
            let d = b.centre_m - c;
            b.inertia_kg_m2
                + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass_kg
        };
        MassProperties {
            mass_kg: m,
            centre_m: c,
            inertia_kg_m2: shifted(self) + shifted(other),
        }
    }
}

/// The rigid body's state: pose of the cabin frame, velocity of its origin (global),
/// angular velocity in the cabin frame, and the accelerations of the last evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyState {
    pub(crate) pose: Pose,
    pub(crate) velocity_m_per_s: Vector3<f64>,
    pub(crate) body_rate_rad_per_s: Vector3<f64>,
    pub(crate) acceleration_m_per_s2: Vector3<f64>,
    pub(crate) body_angular_acceleration: Vector3<f64>,
}

impl BodyState {
    pub(crate) fn at_rest(pose: Pose) -> Self {
        BodyState {
            pose,
            velocity_m_per_s: Vector3::zeros(),
            body_rate_rad_per_s: Vector3::zeros(),
            acceleration_m_per_s2: Vector3::zeros(),
            body_angular_acceleration: Vector3::zeros(),
        }
    }

    /// Angular velocity in global axes, rad/s.
    pub(crate) fn angular_velocity(&self) -> Vector3<f64> {
        self.pose.rotation * self.body_rate_rad_per_s
    }

    /// Velocity of a point fixed in the cabin at `point` (global), m/s.
    pub(crate) fn point_velocity(&self, point: &Point3<f64>) -> Vector3<f64> {
        let r = point - Point3::from(self.pose.translation.vector);
        self.velocity_m_per_s + self.angular_velocity().cross(&r)
    }

    /// Acceleration of a point fixed in the cabin at `point` (global), m/s².
    pub(crate) fn point_acceleration(&self, point: &Point3<f64>) -> Vector3<f64> {
        let r = point - Point3::from(self.pose.translation.vector);
        let w = self.angular_velocity();
        let alpha = self.pose.rotation * self.body_angular_acceleration;
        self.acceleration_m_per_s2 + alpha.cross(&r) + w.cross(&w.cross(&r))
    }
}

/// What drives the body besides its own inertia.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Loads {
    /// External wrench about the cabin origin, global axes (cables, weight, wind).
    pub(crate) wrench: Wrench,
    /// `m_p·a_rel` of the platform, global, N.
    pub(crate) relative_force_n: Vector3<f64>,
    /// Moment of the platform's relative motion about the composite centre of mass,
    /// global, N·m.
    pub(crate) relative_moment_n_m: Vector3<f64>,
}

/// Accelerations of the cabin origin (global) and the body angular acceleration for
/// `loads` on the composite `mass` (cabin frame) at `state`'s pose and rates.
pub(crate) fn accelerations(
    mass: &MassProperties,
    inertia_inverse: &Matrix3<f64>,
    state: &BodyState,
    loads: &Loads,
) -> (Vector3<f64>, Vector3<f64>) {
    let q = state.pose.rotation;
    let c = q * mass.centre_m.coords;
    let force = Vector3::new(loads.wrench[0], loads.wrench[1], loads.wrench[2]);
    let moment_origin = Vector3::new(loads.wrench[3], loads.wrench[4], loads.wrench[5]);
    let moment_centre = moment_origin - c.cross(&force) - loads.relative_moment_n_m;
    let a_centre = (force - loads.relative_force_n) / mass.mass_kg;
    let wb = state.body_rate_rad_per_s;
    let mb = q.inverse() * moment_centre;
    let alpha_b = inertia_inverse * (mb - wb.cross(&(mass.inertia_kg_m2 * wb)));
    let w = q * wb;
    let alpha = q * alpha_b;
    let a_origin = a_centre - alpha.cross(&c) - w.cross(&w.cross(&c));
    (a_origin, alpha_b)
}

/// First half of a kick–drift–kick step of `h` (s): half a kick with the stored
/// accelerations, then the drift.
pub(crate) fn kick_drift(state: &mut BodyState, h: f64) {
    state.velocity_m_per_s += state.acceleration_m_per_s2 * (0.5 * h);
    state.body_rate_rad_per_s += state.body_angular_acceleration * (0.5 * h);
    state.pose.translation.vector += state.velocity_m_per_s * h;
    let spin = UnitQuaternion::from_scaled_axis(state.body_rate_rad_per_s * h);
    state.pose.rotation *= spin;
    state.pose.rotation.renormalize_fast();
}

/// Second half: store the new accelerations and kick with them.
pub(crate) fn kick(state: &mut BodyState, h: f64, a: Vector3<f64>, alpha_b: Vector3<f64>) {
    state.acceleration_m_per_s2 = a;
    state.body_angular_acceleration = alpha_b;
    state.velocity_m_per_s += a * (0.5 * h);
    state.body_rate_rad_per_s += alpha_b * (0.5 * h);
}

/// Kinetic energy of the rigid composite, J.
pub(crate) fn kinetic_energy_j(mass: &MassProperties, state: &BodyState) -> f64 {
    let c = state.pose * mass.centre_m;
    let v = state.point_velocity(&c);
    let wb = state.body_rate_rad_per_s;
    0.5 * mass.mass_kg * v.norm_squared() + 0.5 * wb.dot(&(mass.inertia_kg_m2 * wb))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combining_point_masses_gives_the_textbook_inertia() {
        // Two 1 kg points 2 m apart: I = 2 kg·m² about any axis through the middle
        // normal to the line.
        let a = MassProperties::point(1.0, Point3::new(-1.0, 0.0, 0.0));
        let b = MassProperties::point(1.0, Point3::new(1.0, 0.0, 0.0));
        let ab = a.combined(&b);
        assert_eq!(ab.centre_m, Point3::origin());
        assert!(
            (ab.inertia_kg_m2 - Matrix3::from_diagonal(&Vector3::new(0.0, 2.0, 2.0))).amax()
                < 1e-15
        );
    }

    #[test]
    fn a_free_spinning_body_keeps_its_energy_and_a_pushed_one_accelerates() {
        let mass = MassProperties {
            mass_kg: 2.0,
            centre_m: Point3::new(0.0, 0.0, 0.1),
            inertia_kg_m2: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        };
        let inv = mass.inertia_kg_m2.try_inverse().unwrap();
        let mut s = BodyState::at_rest(Pose::identity());
        s.body_rate_rad_per_s = Vector3::new(0.3, 0.01, 0.2);
        let none = Loads {
            wrench: Wrench::zeros(),
            relative_force_n: Vector3::zeros(),
            relative_moment_n_m: Vector3::zeros(),
        };
        let e0 = kinetic_energy_j(&mass, &s);
        for _ in 0..10_000 {
            kick_drift(&mut s, 1e-3);
            let (a, al) = accelerations(&mass, &inv, &s, &none);
            kick(&mut s, 1e-3, a, al);
        }
        let e1 = kinetic_energy_j(&mass, &s);
        // The gyroscopic term is taken at the half-step rate, which is not exactly
        // energy-preserving: ~2·10⁻⁴ over 10 s at 0.36 rad/s, against a cabin that turns
        // at milliradians per second.
        assert!(((e1 - e0) / e0).abs() < 5e-4, "{e0} → {e1}");
        let mut s = BodyState::at_rest(Pose::identity());
        let push = Loads {
            wrench: Wrench::new(0.0, 0.0, 4.0, 0.0, 0.0, 0.0),
            ..none
        };
        let c = Point3::new(0.0, 0.0, 0.1);
        // Apply the force at the centre of mass: a moment about the origin of c × F = 0
        // here, since F ∥ c.
        let (a, al) = accelerations(&mass, &inv, &s, &push);
        kick(&mut s, 0.0, a, al);
        assert!((s.point_acceleration(&c) - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
    }
}
