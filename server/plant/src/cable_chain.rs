//! One cable as a chain of lumped masses: its transverse and axial dynamics, which the
//! quasi-static catenary (`cables.rs`) leaves out.
//!
//! The unstretched cable of length `L0` is cut into `n` equal segments; node 0 is the
//! cabin end, node `n` the anchor (the pulley at the tower top), both moved by their
//! owners; the `n − 1` interior nodes each carry one segment's mass `μ·L0/n`, and each
//! end carries half a segment, which its owner takes (the anchor's half on the tower,
//! the cabin's half as part of the force on the cabin). A segment pulls along itself
//! with the Kelvin–Voigt tension `T = EA·ε + β·EA·dε/dt`, `ε = (l − l0)/l0`, and only
//! while it is stretched and `T > 0` (a rope cannot push). Across itself it is damped
//! by `β·(EA·ε/l)` on its ends' relative velocity: with the axial part, the damping is
//! `β` times the segment's tangent stiffness — the stiffness-proportional damping the
//! quasi-static model applies to the whole cable (`β·K·v`), here segment by segment,
//! so a swinging rope is damped at `ζ = β·ω/2` (1.6 % at 1 Hz for β = 5 ms). Its own
//! weight and the wind's drag on it go half to each of its nodes. The drag is the
//! cross-flow force `½ρ·Cd·D·l·|u_n|·u_n` on the wind's component `u_n` normal to the
//! segment, relative to the segment's mean velocity.
//!
//! When a winch pays out, every segment's rest length grows by the same share (the
//! chain keeps its nodes; the material runs through them). The axial momentum of the
//! paid-out rope is left out: at the winches' ≤ 0.7 m/s it is `μ·v² ≤ 0.07 N` against
//! tensions of hundreds of newtons.
//!
//! # Integration
//! Linearly implicit BDF2, one linear solve per step. Explicit integration is out of
//! the question at the plant's 1 ms step: a 16-segment chain of the 50 m model's rope
//! has axial modes up to `2·√(k/m) ≈ 3.4·10³ rad/s`, and the rope's own damping makes
//! them stiffer still for an explicit scheme — its step limit is about `2/(β·ω²)`,
//! some 35 µs. BDF2 is A-stable and damps those modes as they are damped physically,
//! while its numerical damping of a slow mode is of order `(ω·h)³`: under 10⁻⁶ per
//! cycle on the cables' first transverse modes (~1 Hz) at h = 1 ms, where backward
//! Euler would take `ω·h/2 ≈ 0.4 %` of critical. Each step linearises the nodal forces
//! about the predicted state (the segments' tangent stiffness `EA/l0·eeᵀ + T/l·(I −
//! eeᵀ)` and their damping; the drag's small derivative is left to the right-hand
//! side) and solves the block-tridiagonal system of 3×3 blocks by block
//! Gaussian elimination, `O(n)`. A step after a change of step length, or the first,
//! is backward Euler.
//!
//! The chain allocates its arrays when it is made and nothing per step.

use feedtrack_control::catenary::{CatenaryError, ElasticCable, SolverOptions, Span};
use nalgebra::{DMatrix, Matrix3, Point3, Vector3};

/// What one chain cable is made of, and the air around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainProperties {
    /// Axial stiffness `EA`, N.
    pub axial_stiffness_n: f64,
    /// Mass per unstretched length `μ`, kg/m.
    pub mass_per_length_kg_per_m: f64,
    /// Stiffness-proportional damping time `β`, s: the tension `β·EA·dε/dt` on top of
    /// `EA·ε`, and `β·EA·ε/l` across each segment.
    pub damping_s: f64,
    /// Gravity, m/s² (along −z).
    pub gravity_m_per_s2: f64,
    /// Drag per length per squared normal wind speed, `½ρ·Cd·D`, kg/m².
    pub drag_kg_per_m2: f64,
}

impl ChainProperties {
    /// The catenary of the same rope: `EA` and weight per length `μ·g`.
    pub fn catenary(&self) -> ElasticCable {
        ElasticCable::new(
            self.axial_stiffness_n,
            self.mass_per_length_kg_per_m * self.gravity_m_per_s2,
        )
    }

    fn check(&self) -> Result<(), ChainError> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if self.axial_stiffness_n.is_finite()
            && self.axial_stiffness_n > 0.0
            && self.mass_per_length_kg_per_m.is_finite()
            && self.mass_per_length_kg_per_m > 0.0
            && ok(self.damping_s)
            && ok(self.gravity_m_per_s2)
            && ok(self.drag_kg_per_m2)
        {
            Ok(())
        } else {
            Err(ChainError::InvalidParameter)
        }
    }
}

/// Why a chain cable could not be made.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// A property, a length or the segment count is out of its range (two segments at
    /// least, finite positive lengths).
    #[error("invalid chain cable parameter")]
    InvalidParameter,
    /// The catenary that gives the chain its starting shape failed.
    #[error("no catenary joins the ends: {0}")]
    Catenary(CatenaryError),
    /// The static shape did not converge.
    #[error("the chain's static shape did not converge (residual {residual_n} N)")]
    NotSettled {
        /// Largest nodal force left, N.
        residual_n: f64,
    },
}

/// The two ends' positions and velocities at the end of a step, global, m and m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainEnds {
    /// The cabin end (node 0).
    pub cabin_m: Point3<f64>,
    /// Velocity of the cabin end.
    pub cabin_m_per_s: Vector3<f64>,
    /// The anchor (node `n`).
    pub anchor_m: Point3<f64>,
    /// Velocity of the anchor.
    pub anchor_m_per_s: Vector3<f64>,
}

impl ChainEnds {
    /// Ends that stand still.
    pub fn still(cabin_m: Point3<f64>, anchor_m: Point3<f64>) -> Self {
        ChainEnds {
            cabin_m,
            cabin_m_per_s: Vector3::zeros(),
            anchor_m,
            anchor_m_per_s: Vector3::zeros(),
        }
    }
}

/// One segment's state at an evaluation. Its stiffness and damping are both of the
/// form `a·eeᵀ + b·(I − eeᵀ)`: kept as the pairs `(a, b)`, so a block of the step's
/// matrix is one outer product.
#[derive(Debug, Clone, Copy)]
struct Segment {
    /// Unit vector from its lower-numbered node to the other.
    e: Vector3<f64>,
    /// Its tension, N (zero when slack).
    tension_n: f64,
    /// Its pull on its lower-numbered node, N: the tension along `e` and the damping
    /// across it (minus this on the other node).
    pull_n: Vector3<f64>,
    /// Tangent stiffness along and across `e`, N/m.
    stiffness: (f64, f64),
    /// Damping along and across `e`, N·s/m.
    damping: (f64, f64),
    /// Drag on the whole segment, N.
    drag_n: Vector3<f64>,
}

impl Segment {
    fn slack() -> Segment {
        Segment {
            e: Vector3::z(),
            tension_n: 0.0,
            pull_n: Vector3::zeros(),
            stiffness: (0.0, 0.0),
            damping: (0.0, 0.0),
            drag_n: Vector3::zeros(),
        }
    }

    /// `a·eeᵀ + b·(I − eeᵀ)` for `(a, b)`.
    fn along_across(&self, (a, b): (f64, f64)) -> Matrix3<f64> {
        Matrix3::identity() * b + self.e * self.e.transpose() * (a - b)
    }
}

/// A natural mode of small oscillation about the chain's present shape.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainMode {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Displacement of each interior node (1 … n − 1), of unit norm over all of them.
    pub shape: Vec<Vector3<f64>>,
}

/// One cable as a lumped-mass chain.
#[derive(Debug, Clone)]
pub struct ChainCable {
    props: ChainProperties,
    segments: usize,
    /// Rest length of each segment, m, and its rate of change over the last step, m/s.
    rest_m: f64,
    rest_rate_m_per_s: f64,
    /// Node positions and velocities (0 the cabin end, `segments` the anchor).
    x: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    /// The step before, for BDF2; `None` when the next step must be backward Euler.
    previous: Option<History>,
    x_old: Vec<Vector3<f64>>,
    v_old: Vec<Vector3<f64>>,
    /// Scratch, sized once: segment states, their blocks of the step's matrix, the
    /// eliminated diagonal blocks' inverses and the right-hand side.
    seg: Vec<Segment>,
    blocks: Vec<Matrix3<f64>>,
    pivot_inv: Vec<Matrix3<f64>>,
    rhs: Vec<Vector3<f64>>,
}

#[derive(Debug, Clone, Copy)]
struct History {
    step_s: f64,
}

impl ChainCable {
    /// The chain hanging at rest between still ends with unstretched length
    /// `unstretched_m`, in the steady wind `wind_m_per_s`: started on the elastic
    /// catenary through the ends and settled by Newton's method to the chain's own
    /// static shape (nodal forces below 1 µN).
    pub fn at_rest(
        props: ChainProperties,
        segments: usize,
        cabin_m: &Point3<f64>,
        anchor_m: &Point3<f64>,
        unstretched_m: f64,
        wind_m_per_s: &Vector3<f64>,
    ) -> Result<Self, ChainError> {
        props.check()?;
        if segments < 2 || !(unstretched_m.is_finite() && unstretched_m > 0.0) {
            return Err(ChainError::InvalidParameter);
        }
        let catenary = props.catenary();
        let d = anchor_m - cabin_m;
        let horizontal = Vector3::new(d.x, d.y, 0.0);
        let span = Span::new(horizontal.norm(), d.z);
        let solved = catenary
            .solve(span, unstretched_m, &SolverOptions::default(), None)
            .map_err(ChainError::Catenary)?;
        let across = horizontal / span.horizontal_m;
        let x: Vec<Vector3<f64>> = (0..=segments)
            .map(|i| {
                if i == segments {
                    return anchor_m.coords;
                }
                let s = unstretched_m * i as f64 / segments as f64;
                let at = catenary.span_of(solved.lower_end(), s);
                cabin_m.coords + across * at.horizontal_m + Vector3::z() * at.vertical_m
            })
            .collect();
        let nodes = segments + 1;
        let mut chain = ChainCable {
            props,
            segments,
            rest_m: unstretched_m / segments as f64,
            rest_rate_m_per_s: 0.0,
            v: vec![Vector3::zeros(); nodes],
            x_old: x.clone(),
            v_old: vec![Vector3::zeros(); nodes],
            x,
            previous: None,
            seg: vec![Segment::slack(); segments],
            blocks: vec![Matrix3::zeros(); segments],
            pivot_inv: vec![Matrix3::zeros(); nodes],
            rhs: vec![Vector3::zeros(); nodes],
        };
        chain.settle(wind_m_per_s)?;
        Ok(chain)
    }

    /// Newton's method on the interior nodes' static balance, ends held, each step
    /// halved until it lowers the largest nodal force (a coarse chain started on the
    /// catenary can otherwise overshoot into a slack segment).
    fn settle(&mut self, wind_m_per_s: &Vector3<f64>) -> Result<(), ChainError> {
        const TOLERANCE_N: f64 = 1e-6;
        let mut residual = self.static_residual(wind_m_per_s);
        for _ in 0..100 {
            if residual < TOLERANCE_N {
                self.v.fill(Vector3::zeros());
                self.x_old.copy_from_slice(&self.x);
                self.v.fill(Vector3::zeros());
                self.v_old.fill(Vector3::zeros());
                self.previous = None;
                return Ok(());
            }
            // K·Δx = −f with K = ∂f/∂x = −(tangent stiffness): (Σ S)·Δx = f.
            if !self.solve(0.0, 1.0, 0.0) {
                break;
            }
            // The start and the step in the history's buffers, which a settled chain
            // resets anyway: settling allocates nothing.
            self.x_old.copy_from_slice(&self.x);
            self.v_old.copy_from_slice(&self.rhs);
            let mut scale = 1.0;
            loop {
                for i in 1..self.segments {
                    self.x[i] = self.x_old[i] + self.v_old[i] * scale;
                }
                let r = self.static_residual(wind_m_per_s);
                if r < residual || scale < 1e-3 {
                    residual = r;
                    break;
                }
                scale *= 0.5;
            }
        }
        Err(ChainError::NotSettled {
            residual_n: residual,
        })
    }

    /// The largest static force on an interior node, N, with the forces left in `rhs`.
    fn static_residual(&mut self, wind_m_per_s: &Vector3<f64>) -> f64 {
        self.evaluate_segments(wind_m_per_s);
        let mut residual: f64 = 0.0;
        for i in 1..self.segments {
            self.rhs[i] = self.nodal_force(i);
            residual = residual.max(self.rhs[i].amax());
        }
        residual
    }

    /// Advances the chain by `h_s` to the ends in `ends` and the unstretched length
    /// `unstretched_m` (both as they are at the end of the step), in the wind
    /// `wind_m_per_s`. Allocates nothing.
    pub fn step(
        &mut self,
        h_s: f64,
        ends: &ChainEnds,
        unstretched_m: f64,
        wind_m_per_s: &Vector3<f64>,
    ) {
        if !(h_s > 0.0 && h_s.is_finite()) {
            return;
        }
        let n = self.segments;
        let rest_new = unstretched_m / n as f64;
        self.rest_rate_m_per_s = (rest_new - self.rest_m) / h_s;
        self.rest_m = rest_new;
        let bdf2 = self.previous.is_some_and(|p| p.step_s == h_s);
        let gamma = if bdf2 { 2.0 * h_s / 3.0 } else { h_s };
        // Predicted state: x̂, v̂ from the history, then x* = x̂ + γ·v̂ with v* = v̂, so
        // that (M − γC − γ²K)·Δv = γ·f(x*, v*) gives v = v̂ + Δv and x = x̂ + γ·v.
        for i in 1..n {
            let (xh, vh) = if bdf2 {
                (
                    (4.0 * self.x[i] - self.x_old[i]) / 3.0,
                    (4.0 * self.v[i] - self.v_old[i]) / 3.0,
                )
            } else {
                (self.x[i], self.v[i])
            };
            self.x_old[i] = self.x[i];
            self.v_old[i] = self.v[i];
            // x holds x̂ until the end of the step, v holds v̂; x* goes in x for the
            // evaluation and is undone below.
            self.x[i] = xh + vh * gamma;
            self.v[i] = vh;
        }
        // The ends are their owners': no history of theirs is kept.
        self.x[0] = ends.cabin_m.coords;
        self.v[0] = ends.cabin_m_per_s;
        self.x[n] = ends.anchor_m.coords;
        self.v[n] = ends.anchor_m_per_s;
        self.evaluate_segments(wind_m_per_s);
        let m = self.node_mass_kg();
        for i in 1..n {
            self.rhs[i] = self.nodal_force(i) * gamma;
        }
        if self.solve(m, gamma * gamma, gamma) {
            for i in 1..n {
                let vh = self.v[i];
                let v = vh + self.rhs[i];
                // x* − γ·v̂ = x̂.
                self.x[i] += (v - vh) * gamma;
                self.v[i] = v;
            }
            self.previous = Some(History { step_s: h_s });
        } else {
            // A singular system cannot come from a mass matrix plus positive
            // semi-definite stiffness; keep the prediction and restart the history.
            self.previous = None;
        }
        // The ends' pulls at the step's end; the interior segments are evaluated
        // afresh at the next step's prediction.
        self.seg[0] = self.segment(0, wind_m_per_s);
        self.seg[n - 1] = self.segment(n - 1, wind_m_per_s);
    }

    /// Mass of an interior node, kg.
    fn node_mass_kg(&self) -> f64 {
        self.props.mass_per_length_kg_per_m * self.rest_m
    }

    /// Every segment's tension, stiffness and drag at the present positions and
    /// velocities.
    fn evaluate_segments(&mut self, wind: &Vector3<f64>) {
        for j in 0..self.segments {
            self.seg[j] = self.segment(j, wind);
        }
    }

    /// Segment `j`'s tension, stiffness and drag at the present positions and
    /// velocities, the rest lengths changing at `rest_rate_m_per_s`.
    fn segment(&self, j: usize, wind: &Vector3<f64>) -> Segment {
        let p = &self.props;
        let l0 = self.rest_m;
        let ea = p.axial_stiffness_n;
        let d = self.x[j + 1] - self.x[j];
        let l = d.norm();
        if l.is_nan() || l <= 0.0 {
            return Segment::slack();
        }
        let e = d / l;
        let dv = self.v[j + 1] - self.v[j];
        let strain = (l - l0) / l0;
        let strain_rate = e.dot(&dv) / l0 - l * self.rest_rate_m_per_s / (l0 * l0);
        let tension = ea * (strain + p.damping_s * strain_rate);
        let u = wind - (self.v[j + 1] + self.v[j]) * 0.5;
        let u_n = u - e * e.dot(&u);
        let drag_n = u_n * (p.drag_kg_per_m2 * l * u_n.norm());
        // Taut is decided by the stretch alone: a stretched segment shortening fast
        // pulls with nothing (a rope cannot push), but it keeps its stiffness and
        // damping in the step's linearisation, or the implicit step would let its
        // nodes fly apart unchecked within the step.
        if l > l0 {
            let tension = tension.max(0.0);
            let elastic_n = ea * strain;
            // Across the segment the damping is β times the geometric stiffness of its
            // elastic tension: the swinging of the rope, and of the cabin on it, is
            // damped as the quasi-static model's β·K·v damps it.
            let across_damping = p.damping_s * elastic_n / l;
            Segment {
                e,
                tension_n: tension,
                pull_n: e * tension + (dv - e * e.dot(&dv)) * across_damping,
                stiffness: (ea / l0, tension / l),
                damping: (p.damping_s * ea / l0, across_damping),
                drag_n,
            }
        } else {
            Segment {
                e,
                drag_n,
                ..Segment::slack()
            }
        }
    }

    /// The force on interior node `i` from its two segments, their drag and its
    /// weight, N.
    fn nodal_force(&self, i: usize) -> Vector3<f64> {
        let below = &self.seg[i - 1];
        let above = &self.seg[i];
        above.pull_n - below.pull_n + (above.drag_n + below.drag_n) * 0.5
            - Vector3::z() * (self.node_mass_kg() * self.props.gravity_m_per_s2)
    }

    /// Solves `(m·I + c·C + k·S)·Δ = rhs` over the interior nodes in place (`rhs`
    /// becomes `Δ`), `C` and `S` the segments' damping and stiffness assembled as
    /// positive semi-definite block-tridiagonal matrices: `(m, γ², γ)` for a step,
    /// `(0, 1, 0)` for a static Newton step. False if a pivot block is singular.
    fn solve(&mut self, mass_kg: f64, k: f64, c: f64) -> bool {
        let n = self.segments;
        for (b, s) in self.blocks.iter_mut().zip(&self.seg) {
            *b = s.along_across((
                s.stiffness.0 * k + s.damping.0 * c,
                s.stiffness.1 * k + s.damping.1 * c,
            ));
        }
        // Forward elimination, with A_i,i+1 = −B_i for B_i the block of segment i:
        // D'_i = A_ii − B_{i−1}·D'_{i−1}⁻¹·B_{i−1}, r'_i = r_i + B_{i−1}·D'_{i−1}⁻¹·r'_{i−1}.
        for i in 1..n {
            let mut diag = Matrix3::identity() * mass_kg + self.blocks[i - 1] + self.blocks[i];
            if i > 1 {
                let b = self.blocks[i - 1];
                let l = b * self.pivot_inv[i - 1];
                diag -= l * b;
                let r = self.rhs[i - 1];
                self.rhs[i] += l * r;
            }
            let Some(inv) = diag.try_inverse() else {
                return false;
            };
            self.pivot_inv[i] = inv;
        }
        // Back substitution: Δ_i = D'_i⁻¹·(r'_i + B_i·Δ_{i+1}).
        let mut next = Vector3::zeros();
        for i in (1..n).rev() {
            let r = if i + 1 < n {
                self.rhs[i] + self.blocks[i] * next
            } else {
                self.rhs[i]
            };
            next = self.pivot_inv[i] * r;
            self.rhs[i] = next;
        }
        true
    }

    /// The force of the cable on the cabin, global, N: the first segment's pull, half
    /// its drag and half its weight.
    pub fn force_on_cabin_n(&self) -> Vector3<f64> {
        let s = &self.seg[0];
        s.pull_n + s.drag_n * 0.5
            - Vector3::z() * (0.5 * self.node_mass_kg() * self.props.gravity_m_per_s2)
    }

    /// The force of the cable on its anchor, global, N.
    pub fn force_on_anchor_n(&self) -> Vector3<f64> {
        let s = &self.seg[self.segments - 1];
        -s.pull_n + s.drag_n * 0.5
            - Vector3::z() * (0.5 * self.node_mass_kg() * self.props.gravity_m_per_s2)
    }

    /// Whether the cable pulls with nothing at the cabin end.
    pub fn is_slack(&self) -> bool {
        self.seg[0].tension_n <= 0.0
    }

    /// Node positions, global, m: 0 the cabin end, `segments()` the anchor.
    pub fn nodes_m(&self) -> impl Iterator<Item = Point3<f64>> + '_ {
        self.x.iter().map(|p| Point3::from(*p))
    }

    /// Each segment's tension, N, from the cabin end up.
    pub fn tensions_n(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.segments).map(|j| self.segment(j, &Vector3::zeros()).tension_n)
    }

    /// Kinetic energy of the interior nodes, J.
    pub fn kinetic_energy_j(&self) -> f64 {
        let m = self.node_mass_kg();
        self.v[1..self.segments]
            .iter()
            .map(|v| 0.5 * m * v.norm_squared())
            .sum()
    }

    /// Strain energy of the taut segments plus the gravitational energy of the
    /// interior nodes and of the ends' half segments (heights from z = 0), J.
    pub fn potential_energy_j(&self) -> f64 {
        let p = &self.props;
        let l0 = self.rest_m;
        let m = self.node_mass_kg();
        let strain: f64 = self
            .x
            .windows(2)
            .map(|w| {
                let stretch = (w[1] - w[0]).norm() - l0;
                if stretch > 0.0 {
                    0.5 * p.axial_stiffness_n / l0 * stretch * stretch
                } else {
                    0.0
                }
            })
            .sum();
        let n = self.segments;
        let heights: f64 =
            self.x[1..n].iter().map(|x| x.z).sum::<f64>() + 0.5 * (self.x[0].z + self.x[n].z);
        strain + m * p.gravity_m_per_s2 * heights
    }

    /// The natural modes of small oscillation about the present shape with the ends
    /// held, lowest first, undamped: the tangent stiffness over the nodal masses.
    /// Allocates (a dense eigenproblem of `3·(n − 1)` unknowns): for analysis, not for
    /// a step.
    pub fn modes(&self) -> Vec<ChainMode> {
        let n = self.segments;
        let dof = 3 * (n - 1);
        let mut k = DMatrix::<f64>::zeros(dof, dof);
        for j in 0..n {
            let segment = self.segment(j, &Vector3::zeros());
            let s = &segment.along_across(segment.stiffness);
            // Segment j joins nodes j and j + 1; interior node i sits at rows 3(i − 1).
            let a = (j >= 1).then(|| 3 * (j - 1));
            let b = (j + 1 < n).then(|| 3 * j);
            for (r, c, sign) in [(a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)] {
                if let (Some(r), Some(c)) = (r, c) {
                    let mut view = k.fixed_view_mut::<3, 3>(r, c);
                    view += s * sign;
                }
            }
        }
        let m = self.node_mass_kg();
        let k = (&k + k.transpose()) * (0.5 / m);
        let eigen = k.symmetric_eigen();
        let mut order: Vec<usize> = (0..dof).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
        order
            .into_iter()
            .map(|c| ChainMode {
                frequency_hz: eigen.eigenvalues[c].max(0.0).sqrt() / std::f64::consts::TAU,
                shape: (0..n - 1)
                    .map(|i| {
                        Vector3::new(
                            eigen.eigenvectors[(3 * i, c)],
                            eigen.eigenvectors[(3 * i + 1, c)],
                            eigen.eigenvectors[(3 * i + 2, c)],
                        )
                    })
                    .collect(),
            })
            .collect()
    }

    /// Moves the cabin end to `at_m` at once (the cabin displaced by hand) and lets the
    /// chain settle to it at rest, in still air: each node first shifted by its share
    /// of the end's move, then Newton's method. Allocates nothing.
    pub fn move_cabin_end(&mut self, at_m: &Point3<f64>) -> Result<(), ChainError> {
        let n = self.segments;
        let moved = at_m.coords - self.x[0];
        for i in 0..n {
            self.x[i] += moved * ((n - i) as f64 / n as f64);
        }
        self.v.fill(Vector3::zeros());
        self.rest_rate_m_per_s = 0.0;
        self.settle(&Vector3::zeros())
    }

    /// Moves interior node `i` by `by_m` (m) and gives it `velocity_m_per_s`, for tests
    /// and what-ifs (a pluck); the next step is backward Euler.
    pub fn displace_node(
        &mut self,
        i: usize,
        by_m: &Vector3<f64>,
        velocity_m_per_s: &Vector3<f64>,
    ) {
        if (1..self.segments).contains(&i) {
            self.x[i] += by_m;
            self.v[i] = *velocity_m_per_s;
            self.previous = None;
        }
    }
}
