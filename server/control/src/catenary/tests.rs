use super::*;

fn opts() -> SolverOptions {
    SolverOptions::default()
}

/// A cable of the 50 m model between a tower top and a cabin near the zenith.
fn typical_span() -> Span {
    Span::new(24.0, 14.5)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn weightless_taut_cable_is_a_straight_spring() {
    let span = typical_span();
    let chord = span.chord_length_m();
    let (sin_t, cos_t) = (span.vertical_m / chord, span.horizontal_m / chord);
    for w in [0.0, 1e-9] {
        let cable = ElasticCable::new(1.8e6, w);
        for l0 in [chord * 0.9999, chord * 0.999, chord * 0.99] {
            let t = cable.axial_stiffness_n * (chord - l0) / l0;
            let c = cable.solve(span, l0, &opts(), None).unwrap();
            assert!(rel(c.horizontal_n, t * cos_t) < 1e-8, "w={w} l0={l0} {c:?}");
            assert!(
                rel(c.vertical_lower_n, t * sin_t) < 1e-8,
                "w={w} l0={l0} {c:?}"
            );
        }
    }
}

/// Textbook inextensible catenary through (0, 0) and (l, h) with length L:
/// `√(L² − h²) = 2a·sinh(l/2a)` for `a = H/w`, solved by bisection; the lowest point
/// sits at `x0 = l/2 − a·atanh(h/L)` and the slope at the lower end is `−sinh(x0/a)`.
fn textbook_catenary(l: f64, h: f64, length: f64, w: f64) -> (f64, f64) {
    let target = (length * length - h * h).sqrt();
    let f = |a: f64| 2.0 * a * (l / (2.0 * a)).sinh() - target;
    let (mut lo, mut hi) = (1e-3 * l, 1e6 * l);
    assert!(f(lo) > 0.0 && f(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = 0.5 * (lo + hi);
    let x0 = 0.5 * l - a * (h / length).atanh();
    let horizontal = w * a;
    (horizontal, -horizontal * (x0 / a).sinh())
}

#[test]
fn inextensible_limit_is_the_textbook_catenary() {
    let span = typical_span();
    let w = ElasticCable::fifty_metre_model().weight_per_length_n_per_m;
    for stretch in [1.0005, 1.002, 1.05, 1.5] {
        let l0 = span.chord_length_m() * stretch;
        let (h_ref, v_ref) = textbook_catenary(span.horizontal_m, span.vertical_m, l0, w);
        for ea in [f64::INFINITY, 1e16] {
            let c = ElasticCable::new(ea, w)
                .solve(span, l0, &opts(), None)
                .unwrap();
            assert!(
                rel(c.horizontal_n, h_ref) < 1e-7,
                "{stretch} {ea}: {c:?} vs {h_ref}"
            );
            let scale = h_ref.hypot(v_ref);
            assert!(
                (c.vertical_lower_n - v_ref).abs() < 1e-7 * scale,
                "{c:?} vs {v_ref}"
            );
        }
    }
}

#[test]
fn inverse_then_forward_round_trips() {
    let cable = ElasticCable::fifty_metre_model();
    for (h_n, v_n, l0) in [
        (450.0, 250.0, 27.9),
        (300.0, -5.0, 26.0),
        (800.0, 600.0, 30.0),
        (20.0, -15.0, 25.0),
    ] {
        let lower = EndTension::new(h_n, v_n);
        let span = cable.span_of(lower, l0);
        let inv = cable.unstretched_length(span, lower).unwrap();
        assert!(rel(inv.unstretched_length_m, l0) < 1e-12, "{inv:?} vs {l0}");
        assert!(inv.span_mismatch.horizontal_m.abs() < 1e-11);
        assert!(inv.span_mismatch.vertical_m.abs() < 1e-11);
        let c = cable.solve(span, l0, &opts(), None).unwrap();
        assert!(rel(c.horizontal_n, h_n) < 1e-9, "{c:?}");
        assert!((c.vertical_lower_n - v_n).abs() < 1e-9 * h_n, "{c:?}");
    }
}

#[test]
fn forward_then_inverse_round_trips() {
    let cable = ElasticCable::fifty_metre_model();
    let span = typical_span();
    for l0 in [27.9, 28.0, 28.1, 30.0] {
        let c = cable.solve(span, l0, &opts(), None).unwrap();
        let inv = cable.unstretched_length(span, c.lower_end()).unwrap();
        assert!((inv.unstretched_length_m - l0).abs() < 1e-9, "{inv:?}");
    }
}

#[test]
fn inverse_reports_a_direction_the_span_does_not_allow() {
    let cable = ElasticCable::fifty_metre_model();
    let span = typical_span();
    let c = cable.solve(span, 28.0, &opts(), None).unwrap();
    let mut tilted = c.lower_end();
    tilted.vertical_n += 20.0;
    let inv = cable.unstretched_length(span, tilted).unwrap();
    assert!(inv.span_mismatch.vertical_m.abs() < 1e-11);
    assert!(inv.span_mismatch.horizontal_m.abs() > 0.1, "{inv:?}");
}

#[test]
fn cable_as_a_whole_is_in_equilibrium() {
    let cable = ElasticCable::fifty_metre_model();
    let span = typical_span();
    let l0 = 28.0;
    let c = cable.solve(span, l0, &opts(), None).unwrap();
    // The same cable seen from the tower: H must be the same, and the vertical
    // components must differ by the cable's weight.
    let flipped = cable
        .solve(
            Span::new(span.horizontal_m, -span.vertical_m),
            l0,
            &opts(),
            None,
        )
        .unwrap();
    assert!(rel(flipped.horizontal_n, c.horizontal_n) < 1e-10);
    let w = cable.weight_per_length_n_per_m;
    let vb = -flipped.vertical_lower_n;
    assert!((vb - c.vertical_lower_n - w * l0).abs() < 1e-8 * c.horizontal_n);
    assert!((-flipped.vertical_upper_n - c.vertical_lower_n).abs() < 1e-8 * c.horizontal_n);
    // Moments about the lower end: the anchor's pull against the weight, whose
    // lever arm is integrated over the shape (Simpson on the closure at each s).
    let n = 2000;
    let ds = l0 / n as f64;
    let mut integral = 0.0;
    for i in 0..=n {
        let s = i as f64 * ds;
        let x = if i == 0 {
            0.0
        } else {
            cable.span_of(c.lower_end(), s).horizontal_m
        };
        let weight = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        integral += weight * x;
    }
    integral *= ds / 3.0;
    let moment = span.horizontal_m * vb - span.vertical_m * c.horizontal_n - w * integral;
    assert!(
        moment.abs() < 1e-8 * c.horizontal_n * span.horizontal_m,
        "{moment}"
    );
}

#[test]
fn lambda_squared_of_the_model_cable_is_of_order_ten() {
    let cable = ElasticCable::fifty_metre_model();
    let span = typical_span();
    let chord = span.chord_length_m();
    let c = cable.solve(span, chord - 0.002, &opts(), None).unwrap();
    let lambda2 = cable.irvine_lambda_squared(span, c.horizontal_n);
    let tension = c.lower_end().magnitude_n();
    // The sagging path is longer than the chord: at the same tension the catenary
    // needs more unstretched length than the straight spring.
    let sag_share = c.unstretched_length_m - chord / (1.0 + tension / cable.axial_stiffness_n);
    let stretch = c.unstretched_length_m * tension / cable.axial_stiffness_n;
    println!(
        "model cable: EA = {:.3} MN, w = {:.4} N/m; span {:.1} x {:.1} m, T = {:.0} N: \
         lambda^2 = {:.1}; sag takes up {:.1} mm of length, stretch gives {:.1} mm",
        cable.axial_stiffness_n / 1e6,
        cable.weight_per_length_n_per_m,
        span.horizontal_m,
        span.vertical_m,
        tension,
        lambda2,
        sag_share * 1e3,
        stretch * 1e3
    );
    assert!((400.0..700.0).contains(&tension));
    assert!(sag_share > 0.2 * stretch && stretch > 0.2 * sag_share);
    assert!((3.0..30.0).contains(&lambda2), "{lambda2}");
}

#[test]
fn force_jacobian_matches_finite_differences() {
    let cable = ElasticCable::fifty_metre_model();
    let anchor = Point3::new(25.0, 0.0, 31.36);
    let p = Point3::new(1.0, -0.7, 17.0);
    let l0 = (anchor - p).norm() - 0.005;
    let f = cable
        .force_on_attachment(&anchor, &p, l0, &opts(), None)
        .unwrap();
    assert!(f.force_n.z > 0.0 && f.force_n.x > 0.0);
    let eps = 1e-5;
    for k in 0..3 {
        let mut dp = Vector3::zeros();
        dp[k] = eps;
        let plus = cable
            .force_on_attachment(&anchor, &(p + dp), l0, &opts(), None)
            .unwrap();
        let minus = cable
            .force_on_attachment(&anchor, &(p - dp), l0, &opts(), None)
            .unwrap();
        let fd = (plus.force_n - minus.force_n) / (2.0 * eps);
        let col = f.jacobian_n_per_m.column(k);
        assert!(
            (fd - col).norm() < 1e-5 * f.jacobian_n_per_m.norm(),
            "{k}: {fd} vs {col}"
        );
    }
}

#[test]
fn length_derivative_matches_finite_differences() {
    let cable = ElasticCable::fifty_metre_model();
    let span = typical_span();
    let l0 = 28.0;
    let c = cable.solve(span, l0, &opts(), None).unwrap();
    let eps = 1e-6;
    let plus = cable.solve(span, l0 + eps, &opts(), None).unwrap();
    let minus = cable.solve(span, l0 - eps, &opts(), None).unwrap();
    let fd = Vector2::new(
        (plus.horizontal_n - minus.horizontal_n) / (2.0 * eps),
        (plus.vertical_lower_n - minus.vertical_lower_n) / (2.0 * eps),
    );
    let d = c.lower_end_per_unstretched_length();
    assert!((fd - d).norm() < 1e-5 * d.norm(), "{fd} vs {d}");
    assert!(d.x < 0.0 && d.y < 0.0);
}

#[test]
fn converges_fast_cold_and_faster_warm() {
    let cable = ElasticCable::fifty_metre_model();
    let span = typical_span();
    let cold = cable.solve(span, 28.0, &opts(), None).unwrap();
    assert!(cold.iterations <= 6, "{cold:?}");
    let moved = Span::new(span.horizontal_m + 1e-3, span.vertical_m - 1e-3);
    let warm = cable
        .solve(moved, 28.0, &opts(), Some(cold.lower_end()))
        .unwrap();
    assert!(warm.iterations <= 3, "{warm:?}");
}

#[test]
fn reports_slack_degenerate_and_invalid_inputs() {
    let span = typical_span();
    let weightless = ElasticCable::new(1.8e6, 0.0);
    let chord = span.chord_length_m();
    assert_eq!(
        weightless.solve(span, chord, &opts(), None),
        Err(CatenaryError::Slack)
    );
    let rigid = ElasticCable::new(f64::INFINITY, 1.0);
    assert_eq!(
        rigid.solve(span, chord * 0.99, &opts(), None),
        Err(CatenaryError::TooShort)
    );
    let cable = ElasticCable::fifty_metre_model();
    assert!(matches!(
        cable.solve(Span::new(0.0, 10.0), 10.0, &opts(), None),
        Err(CatenaryError::DegenerateSpan { .. })
    ));
    assert_eq!(
        cable.solve(span, -1.0, &opts(), None),
        Err(CatenaryError::InvalidParameter)
    );
    assert_eq!(
        ElasticCable::new(-1.0, 1.0).solve(span, 28.0, &opts(), None),
        Err(CatenaryError::InvalidParameter)
    );
    let tight = SolverOptions {
        max_iterations: 1,
        ..opts()
    };
    assert!(matches!(
        cable.solve(span, 28.0, &tight, None),
        Err(CatenaryError::NotConverged { iterations: 1, .. })
    ));
    assert_eq!(
        cable.unstretched_length(span, EndTension::new(0.0, 100.0)),
        Err(CatenaryError::InfeasibleTension)
    );
    // Pulling up at the lower end cannot reach an upper end that is lower still.
    assert_eq!(
        cable.unstretched_length(Span::new(10.0, -5.0), EndTension::new(100.0, 50.0)),
        Err(CatenaryError::InfeasibleTension)
    );
}
