//! The cabin's static equilibrium on its true cables: Newton's method on the six-DOF
//! pose with the analytic stiffness of the catenaries and of the weight.

use feedtrack_control::Pose;
use feedtrack_control::cable_robot::{CABLES, Wrench};
use nalgebra::{Matrix6, Point3, UnitQuaternion, Vector3};

use crate::cabin::MassProperties;
use crate::cables::{CableState, Cables, skew};
use crate::config::PlantError;

/// Iteration cap.
const MAX_ITERATIONS: u32 = 60;
/// Largest wrench residual accepted, N or N·m (10⁻⁶ of the weight).
pub(crate) const TOLERANCE: f64 = 1.5e-3;
/// Largest translation (m) and rotation (rad) of one Newton step.
const MAX_STEP: f64 = 0.05;

/// What acts on the cabin at rest besides its cables' catenaries and its weight: a
/// constant force at a point of the cabin (the steady wind's drag on it), and a
/// constant force added to each cable's pull at its attachment (what a chain cable
/// pulls beyond its catenary).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Extra<'a> {
    pub(crate) force_n: &'a Vector3<f64>,
    /// Where `force_n` acts, cabin frame, m.
    pub(crate) at_m: &'a Point3<f64>,
    pub(crate) cable_offsets_n: &'a [Vector3<f64>; CABLES],
}

/// The net static wrench about the cabin origin: cables, weight of `mass` (cabin
/// frame) and the `extra` forces.
pub(crate) fn static_wrench(
    cables: &mut Cables,
    pose: &Pose,
    l0: &[f64; CABLES],
    mass: &MassProperties,
    gravity: f64,
    extra: &Extra,
) -> (Wrench, CableState) {
    let mut state = cables.evaluate(pose, l0);
    let origin = Point3::from(pose.translation.vector);
    for k in 0..CABLES {
        let point = state.points_m[k];
        let offset = extra.cable_offsets_n[k];
        let moment = (point - origin).cross(&offset);
        state.wrench += Wrench::new(offset.x, offset.y, offset.z, moment.x, moment.y, moment.z);
    }
    let extra = (extra.force_n, extra.at_m);
    let weight = Vector3::new(0.0, 0.0, -mass.mass_kg * gravity);
    let rc = pose.rotation * mass.centre_m.coords;
    let mg = rc.cross(&weight);
    let re = pose.rotation * extra.1.coords;
    let me = re.cross(extra.0);
    let mut w = state.wrench;
    for i in 0..3 {
        w[i] += weight[i] + extra.0[i];
        w[i + 3] += mg[i] + me[i];
    }
    (w, state)
}

/// The pose at which the wrench vanishes, from `guess`.
pub(crate) fn solve(
    cables: &mut Cables,
    guess: &Pose,
    l0: &[f64; CABLES],
    mass: &MassProperties,
    gravity: f64,
    extra: &Extra,
) -> Result<(Pose, CableState), PlantError> {
    let mut pose = *guess;
    let mut residual = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        let (w, state) = static_wrench(cables, &pose, l0, mass, gravity, extra);
        residual = w.amax();
        if residual <= TOLERANCE && !state.slack.iter().any(|&s| s) {
            return Ok((pose, state));
        }
        let origin = Point3::from(pose.translation.vector);
        let mut j = crate::cables::wrench_jacobian(&state, &origin);
        // The weight's moment r_c × W turns with the cabin: ∂/∂θ = [W]×·[r_c]×.
        let weight = Vector3::new(0.0, 0.0, -mass.mass_kg * gravity);
        let rc = pose.rotation * mass.centre_m.coords;
        j.fixed_view_mut::<3, 3>(3, 3)
            .add_assign(&(skew(&weight) * skew(&rc)));
        let step = Matrix6::lu(j).solve(&-w).ok_or(PlantError::NoEquilibrium {
            iterations: 0,
            residual,
        })?;
        let dx = Vector3::from(step.fixed_rows::<3>(0));
        let dt = Vector3::from(step.fixed_rows::<3>(3));
        let scale = (MAX_STEP / dx.norm().max(dt.norm()).max(MAX_STEP)).min(1.0);
        pose.translation.vector += dx * scale;
        pose.rotation = UnitQuaternion::from_scaled_axis(dt * scale) * pose.rotation;
    }
    Err(PlantError::NoEquilibrium {
        iterations: MAX_ITERATIONS,
        residual,
    })
}

use std::ops::AddAssign;
