//! The elastic catenary of one cable: quasi-static, tension-only, uniform weight.
//!
//! One cable hangs in a vertical plane between its lower (cabin) end and its upper
//! (tower) end. With the Lagrangian coordinate `s ∈ [0, L0]` measured along the
//! *unstretched* cable from the lower end, the horizontal tension component `H` is
//! constant and the vertical one grows with the weight carried, `V(s) = V + w·s`.
//! Integrating `dx/ds = H/T + H/EA` and `dz/ds = V(s)/T + V(s)/EA`, with
//! `T(s) = √(H² + V(s)²)`, gives Irvine's elastic catenary with supports at unequal
//! levels (Irvine, *Cable Structures*, 1981, the elastic catenary):
//!
//! ```text
//! l = H·L0/EA + (H/w)·[asinh(V_b/H) − asinh(V_a/H)]                       (I-x)
//! h = (V_a·L0 + w·L0²/2)/EA + (1/w)·[√(H² + V_b²) − √(H² + V_a²)]        (I-z)
//! V_b = V_a + w·L0                                                        (I-v)
//! ```
//!
//! `l` is the horizontal span, `h` the height of the upper end over the lower one,
//! `V_a` the vertical tension component at the lower end and `V_b` at the upper end.
//! The forward problem ([`ElasticCable::solve`]) finds `(H, V_a)` from `(l, h, L0)`
//! by Newton's method on (I-x), (I-z); the inverse problem
//! ([`ElasticCable::unstretched_length`]) finds `L0` from the tension at the lower
//! end, in closed form, because (I-z) with (I-v) is a quadratic in the upper-end
//! tension.
//!
//! The closure equations are evaluated in a rearranged form that divides by `w`
//! nowhere, so a weightless cable (`w = 0`) is the straight elastic spring and the
//! inextensible limit (`EA = ∞`) is the textbook catenary, both without loss of
//! precision.

use nalgebra::{Matrix2, Matrix3, Point3, Vector2, Vector3};
use thiserror::Error;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.806_65;

/// What can go wrong with one cable.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum CatenaryError {
    /// A length, stiffness or weight is non-finite or outside its range
    /// (`EA > 0`, `w ≥ 0`, `L0 > 0`).
    #[error("invalid cable parameter or length")]
    InvalidParameter,
    /// The horizontal span is too small for the horizontal tension to be defined
    /// (a vertical cable), m.
    #[error("horizontal span {horizontal_m} m is degenerate")]
    DegenerateSpan {
        /// The offending horizontal span, m.
        horizontal_m: f64,
    },
    /// No tension-only shape joins the ends: a weightless cable not shorter than its
    /// chord, or an iterate whose horizontal tension fell below the floor in
    /// [`SolverOptions::min_horizontal_tension_n`].
    #[error("cable is slack")]
    Slack,
    /// The requested cabin-end tension cannot reach the upper end (it would need a
    /// negative length or an imaginary upper-end tension), or `H ≤ 0`.
    #[error("requested end tension is infeasible for this span")]
    InfeasibleTension,
    /// An inextensible cable (`EA = ∞`) shorter than the straight line between its
    /// ends.
    #[error("inextensible cable shorter than its chord")]
    TooShort,
    /// Newton's method did not meet the tolerance within the iteration cap.
    #[error("catenary did not converge in {iterations} iterations (residual {residual_m} m)")]
    NotConverged {
        /// Iterations done.
        iterations: u32,
        /// Largest closure residual at the last iterate, m.
        residual_m: f64,
    },
}

/// Elastic and weight properties of one cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticCable {
    /// Axial stiffness `EA`, N (may be `f64::INFINITY` for an inextensible cable).
    pub axial_stiffness_n: f64,
    /// Weight per unit unstretched length `w`, N/m (zero for a weightless cable).
    pub weight_per_length_n_per_m: f64,
}

/// Density of carbon steel used to infer a rope's metallic area from its mass, kg/m³.
pub const STEEL_DENSITY_KG_PER_M3: f64 = 7850.0;

/// Effective elastic modulus of stranded steel wire rope referred to its metallic
/// area, Pa.
///
/// The wires themselves are ~200 GPa, but strand helix and core bedding make a
/// six-strand rope stretch as if it had roughly half that; rope makers quote
/// 90–110 GPa on the metallic area for the usual constructions, so 100 GPa is used.
pub const WIRE_ROPE_MODULUS_PA: f64 = 100.0e9;

impl ElasticCable {
    /// A cable from its axial stiffness `EA` (N) and weight per length `w` (N/m).
    pub fn new(axial_stiffness_n: f64, weight_per_length_n_per_m: f64) -> Self {
        Self {
            axial_stiffness_n,
            weight_per_length_n_per_m,
        }
    }

    /// A steel wire rope from its linear density (kg/m) and effective modulus on the
    /// metallic area (Pa), under gravity `g` (m/s²).
    ///
    /// The metallic area is taken as linear density over [`STEEL_DENSITY_KG_PER_M3`]
    /// rather than from the nominal diameter: the fill factor of a rope varies with
    /// its construction, its mass per metre is what is measured.
    pub fn steel_wire_rope(
        linear_density_kg_per_m: f64,
        modulus_pa: f64,
        gravity_m_per_s2: f64,
    ) -> Self {
        let metallic_area_m2 = linear_density_kg_per_m / STEEL_DENSITY_KG_PER_M3;
        Self::new(
            modulus_pa * metallic_area_m2,
            linear_density_kg_per_m * gravity_m_per_s2,
        )
    }

    /// The 50 m model's cable: 0.14 kg/m steel rope (nominal radius 0.521 cm) at
    /// [`WIRE_ROPE_MODULUS_PA`]; `EA ≈ 1.78 MN`, `w ≈ 1.37 N/m`.
    pub fn fifty_metre_model() -> Self {
        Self::steel_wire_rope(0.14, WIRE_ROPE_MODULUS_PA, STANDARD_GRAVITY_M_PER_S2)
    }

    fn check(&self) -> Result<(), CatenaryError> {
        let ea = self.axial_stiffness_n;
        let w = self.weight_per_length_n_per_m;
        if ea > 0.0 && !ea.is_nan() && w >= 0.0 && w.is_finite() {
            Ok(())
        } else {
            Err(CatenaryError::InvalidParameter)
        }
    }

    /// The span reached by a cable of unstretched length `L0` (m) whose lower end
    /// carries `lower` (N): Irvine's closure (I-x), (I-z) evaluated directly.
    pub fn span_of(&self, lower: EndTension, unstretched_length_m: f64) -> Span {
        let c = self.closure(lower.horizontal_n, lower.vertical_n, unstretched_length_m);
        Span::new(c.x, c.z)
    }

    /// The forward problem: given the span and the unstretched length `L0` (m), the
    /// tension components at both ends.
    ///
    /// Newton's method on (I-x), (I-z) in `(H, V_a)` with the analytic Jacobian, which
    /// is the cable's flexibility matrix and is returned with the solution. The
    /// start is `guess` when given (warm start from the last tick), otherwise the
    /// shallow-parabola estimate from [`Self::initial_guess`].
    pub fn solve(
        &self,
        span: Span,
        unstretched_length_m: f64,
        options: &SolverOptions,
        guess: Option<EndTension>,
    ) -> Result<Catenary, CatenaryError> {
        self.check()?;
        let l0 = unstretched_length_m;
        if !(l0 > 0.0 && l0.is_finite() && span.vertical_m.is_finite()) {
            return Err(CatenaryError::InvalidParameter);
        }
        let chord = span.chord_length_m();
        if span.horizontal_m.is_nan() || span.horizontal_m <= 1e-9 * chord.max(l0) {
            return Err(CatenaryError::DegenerateSpan {
                horizontal_m: span.horizontal_m,
            });
        }
        if self.weight_per_length_n_per_m == 0.0 && l0 >= chord {
            return Err(CatenaryError::Slack);
        }
        if self.axial_stiffness_n == f64::INFINITY && l0 <= chord {
            return Err(CatenaryError::TooShort);
        }
        let start = match guess {
            Some(g) if g.horizontal_n > 0.0 && g.vertical_n.is_finite() => g,
            _ => self.initial_guess(span, l0),
        };
        let (mut h_n, mut v_n) = (start.horizontal_n, start.vertical_n);
        let mut residual = f64::INFINITY;
        for iteration in 1..=options.max_iterations {
            let c = self.closure(h_n, v_n, l0);
            let r = Vector2::new(c.x - span.horizontal_m, c.z - span.vertical_m);
            residual = r.amax();
            if residual <= options.tolerance_m {
                return Ok(self.finish(h_n, v_n, l0, &c, iteration - 1));
            }
            let step = c.flexibility.try_inverse().map(|inv| -(inv * r)).ok_or(
                CatenaryError::NotConverged {
                    iterations: iteration,
                    residual_m: residual,
                },
            )?;
            // Halving H at most per step keeps it positive; the closure equations are
            // monotone enough in H that a damped step still heads for the root.
            let scale = if h_n + step.x < 0.5 * h_n {
                0.5 * h_n / -step.x
            } else {
                1.0
            };
            h_n += scale * step.x;
            v_n += scale * step.y;
            if h_n.is_nan() || h_n < options.min_horizontal_tension_n {
                return Err(CatenaryError::Slack);
            }
        }
        let c = self.closure(h_n, v_n, l0);
        let r = Vector2::new(c.x - span.horizontal_m, c.z - span.vertical_m);
        if r.amax() <= options.tolerance_m {
            return Ok(self.finish(h_n, v_n, l0, &c, options.max_iterations));
        }
        Err(CatenaryError::NotConverged {
            iterations: options.max_iterations,
            residual_m: residual.min(r.amax()),
        })
    }

    /// Starting point for [`Self::solve`]: the shallow inclined parabola.
    ///
    /// Its arc length exceeds the chord `L_c` by `w²·l³·cosθ/(24·H²)` and the
    /// elastic stretch is `L0·H/(EA·cosθ)`; equating `L0 + stretch` to the arc gives
    /// the cubic `(L0/(EA·cosθ))·H³ + (L0 − L_c)·H² − w²l³cosθ/24 = 0`, which has one
    /// positive root, found by Newton from above where the cubic is convex. The
    /// weight is then split evenly between the ends about the chord slope.
    pub fn initial_guess(&self, span: Span, unstretched_length_m: f64) -> EndTension {
        let l0 = unstretched_length_m;
        let w = self.weight_per_length_n_per_m;
        let l = span.horizontal_m;
        let chord = span.chord_length_m();
        let cos_t = l / chord;
        let p3 = l0 / (self.axial_stiffness_n * cos_t);
        let p2 = l0 - chord;
        let k = w * w * l * l * l * cos_t / 24.0;
        let mut h_n = if p3 > 0.0 {
            (2.0 * k / p3).cbrt().max(-2.0 * p2 / p3)
        } else {
            (k / p2.max(f64::MIN_POSITIVE)).sqrt()
        };
        for _ in 0..8 {
            let f = (p3 * h_n + p2) * h_n * h_n - k;
            let df = (3.0 * p3 * h_n + 2.0 * p2) * h_n;
            if df.is_nan() || df <= 0.0 || f <= 0.0 {
                break;
            }
            h_n -= f / df;
        }
        let h_n = if h_n > 0.0 && h_n.is_finite() {
            h_n
        } else {
            // Deep sag or a degenerate cubic: any positive start is better than none.
            w * l0.max(chord)
        };
        EndTension::new(h_n, h_n * span.vertical_m / l - 0.5 * w * l0)
    }

    /// The shallow-sag estimate of the unstretched length that gives horizontal
    /// tension `H` (N) on `span`, m: the inclined parabola's arc
    /// `L_c + w²·l³·cosθ/(24·H²)` unstretched by the chord-wise tension `H/cosθ`.
    ///
    /// Its error is of the order of (sag/span)² of the sag's share of the length; a
    /// starting point for a Newton iteration, not a command.
    pub fn shallow_unstretched_length(&self, span: Span, horizontal_tension_n: f64) -> f64 {
        let w = self.weight_per_length_n_per_m;
        let l = span.horizontal_m;
        let chord = span.chord_length_m();
        let cos_t = l / chord;
        let h_n = horizontal_tension_n;
        let arc = chord + w * w * l * l * l * cos_t / (24.0 * h_n * h_n);
        arc / (1.0 + h_n / (self.axial_stiffness_n * cos_t))
    }

    /// The inverse problem: the unstretched length `L0` (m) that gives tension
    /// `lower` (N) at the lower end of a cable spanning `span`.
    ///
    /// With `D = T_b − T_a`, (I-z) and (I-v) combine into
    /// `w·h = D·(1 + (2·T_a + D)/(2·EA))`, a quadratic in `D`; then
    /// `V_b² = V_a² + D·(2·T_a + D)` and `L0 = (V_b − V_a)/w`. This meets the vertical
    /// closure exactly; the horizontal one holds only if the tension's direction is
    /// one the span allows, and [`UnstretchedLength::span_mismatch`] says by how
    /// much it misses (zero, to rounding, for a tension from [`Self::solve`]).
    /// A weightless cable is solved from the horizontal closure instead.
    pub fn unstretched_length(
        &self,
        span: Span,
        lower: EndTension,
    ) -> Result<UnstretchedLength, CatenaryError> {
        self.check()?;
        let (h_n, va) = (lower.horizontal_n, lower.vertical_n);
        if !(h_n > 0.0 && h_n.is_finite() && va.is_finite()) {
            return Err(CatenaryError::InfeasibleTension);
        }
        let ea = self.axial_stiffness_n;
        let w = self.weight_per_length_n_per_m;
        let ta = h_n.hypot(va);
        let l0 = if w == 0.0 {
            span.horizontal_m / (h_n / ea + h_n / ta)
        } else {
            let beta = 1.0 + ta / ea;
            let disc = beta * beta + 2.0 * span.vertical_m * w / ea;
            if disc < 0.0 {
                return Err(CatenaryError::InfeasibleTension);
            }
            // Rationalised root: no cancellation however small w·h is.
            let d_over_w = 2.0 * span.vertical_m / (beta + disc.sqrt());
            let d = w * d_over_w;
            let vb_sq = va * va + d * (2.0 * ta + d);
            if vb_sq < 0.0 {
                return Err(CatenaryError::InfeasibleTension);
            }
            let vb = if d >= 0.0 || va >= 0.0 {
                vb_sq.sqrt()
            } else {
                -vb_sq.sqrt()
            };
            if va * vb > 0.0 {
                d_over_w * (2.0 * ta + d) / (va + vb)
            } else {
                (vb - va) / w
            }
        };
        if !(l0 > 0.0 && l0.is_finite()) {
            return Err(CatenaryError::InfeasibleTension);
        }
        let reached = self.span_of(lower, l0);
        Ok(UnstretchedLength {
            unstretched_length_m: l0,
            span_mismatch: Span::new(
                reached.horizontal_m - span.horizontal_m,
                reached.vertical_m - span.vertical_m,
            ),
        })
    }

    /// Irvine's cable parameter λ² for this cable on `span` at horizontal tension
    /// `H` (N), in its inclined-cable form
    /// `λ² = (w·L_c·cosθ/H*)² · L_c / (H*·L_e/EA)`, with `L_c` the chord, `θ` its
    /// slope, `H* = H/cosθ` the chord-wise tension and
    /// `L_e = L_c·(1 + (w·L_c·cosθ/H*)²/8)`.
    ///
    /// λ² ≪ 1 means the cable behaves as a taut elastic string, λ² ≫ 1 as an
    /// inextensible catenary; in between both sag and stretch matter.
    pub fn irvine_lambda_squared(&self, span: Span, horizontal_tension_n: f64) -> f64 {
        let chord = span.chord_length_m();
        let cos_t = span.horizontal_m / chord;
        let h_star = horizontal_tension_n / cos_t;
        let sag = self.weight_per_length_n_per_m * chord * cos_t / h_star;
        let l_e = chord * (1.0 + sag * sag / 8.0);
        sag * sag * chord * self.axial_stiffness_n / (h_star * l_e)
    }

    /// The force (N) a cable of unstretched length `L0` (m) exerts on its attachment
    /// point, global frame, with its derivative with respect to the attachment
    /// position (N/m) for simulators that want the cable's stiffness.
    ///
    /// The attachment is the lower end and the anchor the upper end; the cable's
    /// plane is the vertical plane through both.
    pub fn force_on_attachment(
        &self,
        anchor: &Point3<f64>,
        attachment: &Point3<f64>,
        unstretched_length_m: f64,
        options: &SolverOptions,
        guess: Option<EndTension>,
    ) -> Result<CableForce, CatenaryError> {
        let d = anchor - attachment;
        let span = Span::new((d.x * d.x + d.y * d.y).sqrt(), d.z);
        let cat = self.solve(span, unstretched_length_m, options, guess)?;
        let l = span.horizontal_m;
        let e = Vector3::new(d.x / l, d.y / l, 0.0);
        let z = Vector3::z();
        let force = e * cat.horizontal_n + z * cat.vertical_lower_n;
        // Moving the attachment by δp changes the span by (−e·δp, −z·δp); the
        // flexibility matrix maps a span change to (δH, δV).
        let stiff = cat
            .flexibility
            .try_inverse()
            .ok_or(CatenaryError::NotConverged {
                iterations: cat.iterations,
                residual_m: f64::NAN,
            })?;
        let dh_dp = -(e * stiff[(0, 0)] + z * stiff[(0, 1)]);
        let dv_dp = -(e * stiff[(1, 0)] + z * stiff[(1, 1)]);
        let horizontal_projector = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
        let de_dp = -(horizontal_projector - e * e.transpose()) / l;
        let jacobian = e * dh_dp.transpose() + de_dp * cat.horizontal_n + z * dv_dp.transpose();
        Ok(CableForce {
            force_n: force,
            jacobian_n_per_m: jacobian,
            catenary: cat,
        })
    }

    fn finish(&self, h_n: f64, va: f64, l0: f64, c: &Closure, iterations: u32) -> Catenary {
        Catenary {
            horizontal_n: h_n,
            vertical_lower_n: va,
            vertical_upper_n: va + self.weight_per_length_n_per_m * l0,
            unstretched_length_m: l0,
            flexibility: c.flexibility,
            span_per_unstretched_length: c.d_dl0,
            iterations,
        }
    }

    /// (I-x), (I-z) and their derivatives, rewritten in `a = V_a/H`, `b = V_b/H`,
    /// `q = w·L0/H` so that every `1/w` cancels analytically.
    fn closure(&self, h_n: f64, va: f64, l0: f64) -> Closure {
        let ea = self.axial_stiffness_n;
        let w = self.weight_per_length_n_per_m;
        let vb = va + w * l0;
        let a = va / h_n;
        let q = w * l0 / h_n;
        let b = a + q;
        // √(1 + x²) directly: hypot's overflow guard costs more than the rest of the
        // closure and |x| = |V/H| is nowhere near 1e150.
        let ca = (1.0 + a * a).sqrt();
        let cb = (1.0 + b * b).sqrt();
        // r = sinh(asinh b − asinh a)/q, formed without subtracting close numbers.
        let r = if a < 0.0 && b > 0.0 {
            (b * ca - a * cb) / q
        } else {
            let den = b * ca + a * cb;
            if den == 0.0 { 1.0 } else { (a + b) / den }
        };
        let phi_over_q = r * asinh_over_x(r * q);
        let mean_slope = (a + b) / (ca + cb);
        let x = l0 * (h_n / ea + phi_over_q);
        let z = l0 * ((va + vb) / (2.0 * ea) + mean_slope);
        let k = l0 / h_n;
        let cross = -k * mean_slope / (ca * cb);
        let dx_dh = l0 / ea + k * (phi_over_q - r / (ca * cb));
        let dz_dv = l0 / ea + k * r / (ca * cb);
        Closure {
            x,
            z,
            flexibility: Matrix2::new(dx_dh, cross, cross, dz_dv),
            d_dl0: Vector2::new(h_n / ea + 1.0 / cb, vb / ea + b / cb),
        }
    }
}

/// asinh(x)/x, continuous through zero.
fn asinh_over_x(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 1e-8 {
        1.0 - x * x / 6.0
    } else {
        // asinh|x| = ln(1 + |x| + x²/(1 + √(1 + x²))), accurate near zero through
        // ln_1p and without the hypot inside the library's asinh.
        (ax + x * x / (1.0 + (1.0 + x * x).sqrt())).ln_1p() / ax
    }
}

struct Closure {
    x: f64,
    z: f64,
    flexibility: Matrix2<f64>,
    d_dl0: Vector2<f64>,
}

/// The relative position of a cable's upper end over its lower end, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// Horizontal distance between the ends, m (positive).
    pub horizontal_m: f64,
    /// Height of the upper end over the lower end, m (negative if it is below).
    pub vertical_m: f64,
}

impl Span {
    /// A span from its horizontal (m) and vertical (m) parts.
    pub fn new(horizontal_m: f64, vertical_m: f64) -> Self {
        Self {
            horizontal_m,
            vertical_m,
        }
    }

    /// The span from `lower` to `upper`, both in a frame with z up, m.
    pub fn between(lower: &Point3<f64>, upper: &Point3<f64>) -> Self {
        let d = upper - lower;
        Self::new(d.x.hypot(d.y), d.z)
    }

    /// Straight-line distance between the ends, m.
    pub fn chord_length_m(&self) -> f64 {
        self.horizontal_m.hypot(self.vertical_m)
    }
}

/// Tension components at one end of a cable, N: horizontal towards the other end,
/// vertical upwards. At the lower end this is the force the cable exerts on the body
/// it is attached to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndTension {
    /// Horizontal component `H`, N (positive: pulls towards the other end).
    pub horizontal_n: f64,
    /// Vertical component `V`, N (positive: pulls upwards).
    pub vertical_n: f64,
}

impl EndTension {
    /// Tension components from `H` (N) and `V` (N).
    pub fn new(horizontal_n: f64, vertical_n: f64) -> Self {
        Self {
            horizontal_n,
            vertical_n,
        }
    }

    /// Magnitude of the tension, N.
    pub fn magnitude_n(&self) -> f64 {
        self.horizontal_n.hypot(self.vertical_n)
    }
}

/// Convergence controls of [`ElasticCable::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Largest closure residual accepted in either direction, m.
    pub tolerance_m: f64,
    /// Newton iterations before giving up.
    pub max_iterations: u32,
    /// An iterate whose horizontal tension falls below this is declared slack, N.
    pub min_horizontal_tension_n: f64,
}

impl Default for SolverOptions {
    /// 10 pm, 50 iterations, 1 µN: far below anything a winch can resolve, well above
    /// the rounding of the closure on a 30 m cable (~10 fm); at a cable stiffness of
    /// ~60 kN/m, 10 pm is under 1 µN.
    fn default() -> Self {
        Self {
            tolerance_m: 1e-11,
            max_iterations: 50,
            min_horizontal_tension_n: 1e-6,
        }
    }
}

/// A solved cable (forward problem).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Catenary {
    /// Horizontal tension component `H`, the same all along the cable, N.
    pub horizontal_n: f64,
    /// Vertical tension component at the lower (cabin) end `V_a`, N, positive up.
    pub vertical_lower_n: f64,
    /// Vertical tension component at the upper (tower) end `V_b = V_a + w·L0`, N.
    pub vertical_upper_n: f64,
    /// Unstretched length `L0` the solution is for, m.
    pub unstretched_length_m: f64,
    /// Flexibility `∂(l, h)/∂(H, V_a)` at the solution, m/N (symmetric, positive
    /// definite for a hanging cable).
    pub flexibility: Matrix2<f64>,
    /// `∂(l, h)/∂L0` at fixed `(H, V_a)`, dimensionless.
    pub span_per_unstretched_length: Vector2<f64>,
    /// Newton iterations used.
    pub iterations: u32,
}

impl Catenary {
    /// Tension components at the lower (cabin) end, N.
    pub fn lower_end(&self) -> EndTension {
        EndTension::new(self.horizontal_n, self.vertical_lower_n)
    }

    /// Tension components at the upper end, N (pointing down the cable there:
    /// the force on the anchor is minus this, with the horizontal part away from it).
    pub fn upper_end(&self) -> EndTension {
        EndTension::new(self.horizontal_n, self.vertical_upper_n)
    }

    /// How the lower-end tension changes with the unstretched length at fixed ends,
    /// `∂(H, V_a)/∂L0`, N/m (both negative for a taut cable: paying out relaxes it).
    pub fn lower_end_per_unstretched_length(&self) -> Vector2<f64> {
        match self.flexibility.try_inverse() {
            Some(inv) => -(inv * self.span_per_unstretched_length),
            None => Vector2::new(f64::NAN, f64::NAN),
        }
    }
}

/// The result of [`ElasticCable::unstretched_length`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnstretchedLength {
    /// Unstretched length `L0`, m.
    pub unstretched_length_m: f64,
    /// Span reached with this `L0` and the requested tension minus the span asked
    /// for, m; non-zero when the tension's direction is not one the span allows.
    pub span_mismatch: Span,
}

/// The force of one cable on its attachment point, global frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableForce {
    /// Force on the attachment point, N.
    pub force_n: Vector3<f64>,
    /// `∂force/∂(attachment position)`, N/m (the cable's stiffness with its sign:
    /// minus this is the stiffness matrix).
    pub jacobian_n_per_m: Matrix3<f64>,
    /// The planar solution behind it.
    pub catenary: Catenary,
}

#[cfg(test)]
mod tests;
