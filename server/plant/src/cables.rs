//! The six true cables: quasi-static elastic catenaries between the true anchors and the
//! true attachment points, their wrench on the cabin, their stiffness and their energy.
//!
//! Each cable is solved by the control crate's [`ElasticCable::force_on_attachment`],
//! warm-started from the last solution moved along its own stiffness: the span and the
//! unstretched length change by microns per step, so the linear prediction leaves a
//! residual far below the tolerance and one closure evaluation usually suffices.

use feedtrack_control::Pose;
use feedtrack_control::cable_robot::{CABLES, Wrench};
use feedtrack_control::catenary::{Catenary, ElasticCable, EndTension, SolverOptions, Span};
use nalgebra::{Matrix3, Matrix6, Point3, Vector2, Vector3};

/// One cable's state kept between steps for the warm start.
#[derive(Debug, Clone, Copy)]
struct Warm {
    span: Span,
    unstretched_m: f64,
    catenary: Catenary,
}

/// The six true cables.
#[derive(Debug, Clone)]
pub(crate) struct Cables {
    pub(crate) cable: ElasticCable,
    pub(crate) anchors_m: [Point3<f64>; CABLES],
    pub(crate) attachments_m: [Point3<f64>; CABLES],
    options: SolverOptions,
    warm: [Option<Warm>; CABLES],
}

/// The cables' action on the cabin at one pose.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CableState {
    /// Net wrench about the cabin-frame origin, global axes.
    pub(crate) wrench: Wrench,
    /// Force of each cable on its attachment, global, N.
    pub(crate) forces_n: [Vector3<f64>; CABLES],
    /// `∂force/∂(attachment position)` of each cable, N/m.
    pub(crate) jacobians: [Matrix3<f64>; CABLES],
    /// Attachment points, global, m.
    pub(crate) points_m: [Point3<f64>; CABLES],
    /// Each cable's planar solution.
    pub(crate) catenaries: [Catenary; CABLES],
    /// Cables that could not be solved taut and carry nothing.
    pub(crate) slack: [bool; CABLES],
    /// Tension at each cable's cabin end and at its anchor, N (zero when slack).
    pub(crate) cabin_end_tension_n: [f64; CABLES],
    pub(crate) anchor_tension_n: [f64; CABLES],
}

impl CableState {
    /// Nothing pulling anywhere: the start of a sum.
    pub(crate) fn empty() -> Self {
        CableState {
            wrench: Wrench::zeros(),
            forces_n: [Vector3::zeros(); CABLES],
            jacobians: [Matrix3::zeros(); CABLES],
            points_m: [Point3::origin(); CABLES],
            catenaries: [empty_catenary(); CABLES],
            slack: [false; CABLES],
            cabin_end_tension_n: [0.0; CABLES],
            anchor_tension_n: [0.0; CABLES],
        }
    }

    /// Adds cable `k`'s force `force_n` on its attachment `point_m` (global), with
    /// `origin` the cabin-frame origin.
    pub(crate) fn add(
        &mut self,
        k: usize,
        origin: &Point3<f64>,
        point_m: &Point3<f64>,
        force_n: &Vector3<f64>,
    ) {
        let m = (point_m - origin).cross(force_n);
        self.wrench += Wrench::new(force_n.x, force_n.y, force_n.z, m.x, m.y, m.z);
        self.forces_n[k] = *force_n;
        self.points_m[k] = *point_m;
    }
}

impl Cables {
    pub(crate) fn new(
        cable: ElasticCable,
        anchors_m: [Point3<f64>; CABLES],
        attachments_m: [Point3<f64>; CABLES],
        options: SolverOptions,
    ) -> Self {
        Cables {
            cable,
            anchors_m,
            attachments_m,
            options,
            warm: [None; CABLES],
        }
    }

    /// The six cables at `pose` with unstretched lengths `l0` (m).
    pub(crate) fn evaluate(&mut self, pose: &Pose, l0: &[f64; CABLES]) -> CableState {
        let origin = Point3::from(pose.translation.vector);
        let mut state = CableState::empty();
        for k in 0..CABLES {
            let p = pose * self.attachments_m[k];
            let d = self.anchors_m[k] - p;
            let span = Span::new((d.x * d.x + d.y * d.y).sqrt(), d.z);
            let guess = self.warm[k].map(|w| predicted(&w, span, l0[k]));
            let solved = self
                .cable
                .force_on_attachment(&self.anchors_m[k], &p, l0[k], &self.options, guess)
                .or_else(|_| {
                    // The prediction can overshoot after a violent step: retry cold.
                    self.cable.force_on_attachment(
                        &self.anchors_m[k],
                        &p,
                        l0[k],
                        &self.options,
                        None,
                    )
                });
            state.points_m[k] = p;
            let Ok(f) = solved else {
                // Tension-only: a cable that cannot be solved taut is slack and pulls
                // with nothing; its warm start is dropped.
                self.warm[k] = None;
                state.slack[k] = true;
                continue;
            };
            state.add(k, &origin, &p, &f.force_n);
            state.jacobians[k] = f.jacobian_n_per_m;
            state.catenaries[k] = f.catenary;
            state.cabin_end_tension_n[k] = f.catenary.lower_end().magnitude_n();
            state.anchor_tension_n[k] = f.catenary.upper_end().magnitude_n();
            self.warm[k] = Some(Warm {
                span,
                unstretched_m: l0[k],
                catenary: f.catenary,
            });
        }
        state
    }

    /// Forgets the warm starts (after a jump of the cabin).
    pub(crate) fn forget(&mut self) {
        self.warm = [None; CABLES];
    }

    /// Elastic strain energy plus the cables' own gravitational energy, J, for the
    /// solutions in `state` (heights from z = 0).
    pub(crate) fn energy_j(&self, state: &CableState) -> f64 {
        (0..CABLES)
            .filter(|&k| !state.slack[k])
            .map(|k| catenary_energy_j(&self.cable, &state.catenaries[k], state.points_m[k].z))
            .sum()
    }
}

/// The warm start moved along the cable's own stiffness: `(H, V_a)` + `K·Δspan` +
/// `∂(H, V_a)/∂L0 · ΔL0`.
fn predicted(w: &Warm, span: Span, l0: f64) -> EndTension {
    let c = &w.catenary;
    let lower = c.lower_end();
    let Some(stiffness) = c.flexibility.try_inverse() else {
        return lower;
    };
    let d_span = Vector2::new(
        span.horizontal_m - w.span.horizontal_m,
        span.vertical_m - w.span.vertical_m,
    );
    let d = stiffness * (d_span - c.span_per_unstretched_length * (l0 - w.unstretched_m));
    let guess = EndTension::new(lower.horizontal_n + d.x, lower.vertical_n + d.y);
    if guess.horizontal_n > 0.5 * lower.horizontal_n && guess.vertical_n.is_finite() {
        guess
    } else {
        lower
    }
}

fn empty_catenary() -> Catenary {
    Catenary {
        horizontal_n: 0.0,
        vertical_lower_n: 0.0,
        vertical_upper_n: 0.0,
        unstretched_length_m: 0.0,
        flexibility: nalgebra::Matrix2::zeros(),
        span_per_unstretched_length: Vector2::zeros(),
        iterations: 0,
    }
}

/// Potential energy of one hanging cable, J: the strain energy `∫T²/(2EA) ds` plus
/// `∫w·z ds` over the unstretched length, with the lower end at height `z_lower_m`.
///
/// With `V(σ) = V_a + wσ` and `z(σ)` the height of material point σ above the lower end,
/// `∫w·z = w·[L0·z_a + ∫(L0 − σ)·z'(σ) dσ]` by parts, and both integrals are closed
/// forms in `V`; the cable's force on its end is minus the gradient of this energy.
pub(crate) fn catenary_energy_j(cable: &ElasticCable, c: &Catenary, z_lower_m: f64) -> f64 {
    let ea = cable.axial_stiffness_n;
    let w = cable.weight_per_length_n_per_m;
    let (h, va, vb, l0) = (
        c.horizontal_n,
        c.vertical_lower_n,
        c.vertical_upper_n,
        c.unstretched_length_m,
    );
    let strain = (h * h * l0 + l0 * (vb * vb + va * vb + va * va) / 3.0) / (2.0 * ea);
    let ta = h.hypot(va);
    let tb = h.hypot(vb);
    let inextensible = (vb * (tb - ta) - 0.5 * (vb * tb - va * ta)
        + 0.5 * h * h * ((vb / h).asinh() - (va / h).asinh()))
        / (w * w);
    let elastic = l0 * l0 * (vb + 2.0 * va) / (6.0 * ea);
    strain + w * (l0 * z_lower_m + inextensible + elastic)
}

impl Cables {
    /// `∂force/∂(attachment position)` of cable `k` of `state` (solved at its attachment
    /// point with free length `l0`) with a lead of `lead_m` down its tower between the drum and the anchor pulley: the lead stretches with
    /// the anchor tension `T` and so hands cable to the free span, `l0 = paid −
    /// lead/(1 + T/EA)` — a compliance in series with the span. With
    /// `c = ∂l0/∂T = lead/(EA·(1 + T/EA)²)`, a move `δp` changes the free length by
    /// `δl0 = c·(∂T/∂p·δp + ∂T/∂l0·δl0)`, and the force by `J·δp + ∂F/∂l0·δl0`. The
    /// partial derivatives by central differences of the catenary; `None` when the cable
    /// is slack or cannot be solved taut near its attachment.
    pub(crate) fn jacobian_with_lead(
        &self,
        state: &CableState,
        k: usize,
        l0: f64,
        lead_m: f64,
    ) -> Option<Matrix3<f64>> {
        if state.slack[k] {
            return None;
        }
        let point = &state.points_m[k];
        let anchor = self.anchors_m[k];
        let solve = |p: &Point3<f64>, l0: f64| {
            self.cable
                .force_on_attachment(&anchor, p, l0, &self.options, None)
                .ok()
        };
        let tension =
            |f: &feedtrack_control::catenary::CableForce| f.catenary.upper_end().magnitude_n();
        let ea = self.cable.axial_stiffness_n;
        let c = lead_m / (ea * (1.0 + state.anchor_tension_n[k] / ea).powi(2));
        let dl = 1e-6 * l0;
        let (longer, shorter) = (solve(point, l0 + dl)?, solve(point, l0 - dl)?);
        let df_dl0 = (longer.force_n - shorter.force_n) / (2.0 * dl);
        let dt_dl0 = (tension(&longer) - tension(&shorter)) / (2.0 * dl);
        let dp = 1e-6;
        let mut dt_dp = Vector3::zeros();
        for axis in 0..3 {
            let mut e = Vector3::zeros();
            e[axis] = dp;
            let (ahead, behind) = (solve(&(point + e), l0)?, solve(&(point - e), l0)?);
            dt_dp[axis] = (tension(&ahead) - tension(&behind)) / (2.0 * dp);
        }
        let dl0_dp = dt_dp * (c / (1.0 - c * dt_dl0));
        Some(state.jacobians[k] + df_dl0 * dl0_dp.transpose())
    }
}

/// The derivative of the cables' wrench (about the cabin origin) with respect to a
/// small twist `[δx; δθ]` of the cabin (translation of the origin, rotation vector),
/// global axes: the cables' stiffness with its sign.
pub(crate) fn wrench_jacobian(state: &CableState, origin: &Point3<f64>) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    for k in 0..CABLES {
        let r = state.points_m[k] - origin;
        let f = state.forces_n[k];
        let jk = state.jacobians[k];
        // δp = δx − [r]×·δθ; δF = J·δp; δM = δr × F + r × δF with δr = −[r]×·δθ.
        let rx = skew(&r);
        let fx = skew(&f);
        let df_dx = jk;
        let df_dt = -jk * rx;
        let dm_dx = rx * jk;
        let dm_dt = fx * rx - rx * jk * rx;
        j.fixed_view_mut::<3, 3>(0, 0).add_assign(&df_dx);
        j.fixed_view_mut::<3, 3>(0, 3).add_assign(&df_dt);
        j.fixed_view_mut::<3, 3>(3, 0).add_assign(&dm_dx);
        j.fixed_view_mut::<3, 3>(3, 3).add_assign(&dm_dt);
    }
    j
}

/// The cross-product matrix: `skew(a)·b = a × b`.
pub(crate) fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

use std::ops::AddAssign;

#[cfg(test)]
mod tests {
    use super::*;

    /// The force on the attachment is minus the gradient of the energy: checked by
    /// central differences of the closed form.
    #[test]
    fn cable_force_is_minus_the_gradient_of_its_energy() {
        let cable = ElasticCable::fifty_metre_model();
        let anchor = Point3::new(25.0, 0.0, 31.36);
        let p = Point3::new(0.4, 0.3, 17.2);
        let l0 = 28.6;
        let options = SolverOptions::default();
        let energy = |q: Point3<f64>| {
            let f = cable
                .force_on_attachment(&anchor, &q, l0, &options, None)
                .unwrap();
            catenary_energy_j(&cable, &f.catenary, q.z)
        };
        let f = cable
            .force_on_attachment(&anchor, &p, l0, &options, None)
            .unwrap();
        let h = 1e-5;
        for axis in 0..3 {
            let mut e = Vector3::zeros();
            e[axis] = h;
            let grad = (energy(p + e) - energy(p - e)) / (2.0 * h);
            let force = f.force_n[axis];
            assert!(
                (grad + force).abs() < 1e-4 * force.abs().max(1.0),
                "axis {axis}: −∂E/∂p = {} against F = {force}",
                -grad
            );
        }
    }

    #[test]
    fn wrench_jacobian_matches_finite_differences() {
        let robot = feedtrack_control::cable_robot::CableRobot::fifty_metre_model();
        let pose = Pose::translation(0.1, -0.2, 17.1);
        let l0 = robot
            .sag_compensated(&pose, &Wrench::zeros(), None)
            .unwrap()
            .unstretched_m;
        let l0: [f64; CABLES] = std::array::from_fn(|k| l0[k]);
        let mut cables = Cables::new(
            robot.cable,
            robot.geometry.anchors_m,
            robot.geometry.attachments_m,
            SolverOptions::default(),
        );
        let s = cables.evaluate(&pose, &l0);
        let j = wrench_jacobian(&s, &Point3::from(pose.translation.vector));
        let h = 1e-6;
        for col in 0..6 {
            let mut twist = nalgebra::Vector6::zeros();
            twist[col] = h;
            let moved = |sign: f64| {
                let t = twist * sign;
                let mut p = pose;
                p.translation.vector += t.fixed_rows::<3>(0);
                p.rotation =
                    nalgebra::UnitQuaternion::from_scaled_axis(Vector3::from(t.fixed_rows::<3>(3)))
                        * p.rotation;
                let mut c = cables.clone();
                c.forget();
                c.evaluate(&p, &l0).wrench
            };
            let fd = (moved(1.0) - moved(-1.0)) / (2.0 * h);
            let err = (fd - j.column(col)).amax();
            assert!(err < 1e-3 * j.amax(), "column {col}: {err} vs {}", j.amax());
        }
    }
}
