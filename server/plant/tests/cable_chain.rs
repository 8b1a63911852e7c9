//! The lumped-mass cable against two independent references: Irvine's elastic
//! catenary (the control crate's quasi-static model) in the static limit, and the
//! small-oscillation theory of a suspended cable — the taut string's
//! `f_n = (n/2L)·√(T/μ)` for the out-of-plane and in-plane antisymmetric modes, and
//! Irvine's `tan(β/2) = β/2 − (4/λ²)·(β/2)³` for the first symmetric in-plane mode,
//! whose frequency the cable's sag raises.

use feedtrack_control::catenary::{ElasticCable, SolverOptions, Span};
use feedtrack_plant::cable_chain::{ChainCable, ChainEnds, ChainMode, ChainProperties};
use nalgebra::{Point3, Vector3};

const G: f64 = 9.806_65;

/// The 50 m model's true rope: EA = 0.85 × 1.78 MN, w = 1.07 × 1.373 N/m.
fn rope(damping_s: f64) -> ChainProperties {
    let model = ElasticCable::fifty_metre_model();
    ChainProperties {
        axial_stiffness_n: model.axial_stiffness_n * 0.85,
        mass_per_length_kg_per_m: model.weight_per_length_n_per_m * 1.07 / G,
        damping_s,
        gravity_m_per_s2: G,
        drag_kg_per_m2: 0.0,
    }
}

/// A level span of 25 m, its unstretched length chosen for H ≈ 500 N.
fn level() -> (Point3<f64>, Point3<f64>, f64) {
    let (a, b) = (Point3::new(0.0, 0.0, 20.0), Point3::new(25.0, 0.0, 20.0));
    let l0 = rope(0.0)
        .catenary()
        .shallow_unstretched_length(Span::new(25.0, 0.0), 500.0);
    (a, b, l0)
}

/// A cable of the paper's track start: cabin end to a tower top 14.2 m higher, its
/// unstretched length chosen for H ≈ 450 N.
fn inclined() -> (Point3<f64>, Point3<f64>, f64) {
    let (a, b) = (Point3::new(0.4, 0.3, 17.2), Point3::new(25.0, 0.0, 31.36));
    let l0 = rope(0.0)
        .catenary()
        .shallow_unstretched_length(Span::between(&a, &b), 450.0);
    (a, b, l0)
}

fn chain(props: ChainProperties, n: usize, ends: (Point3<f64>, Point3<f64>, f64)) -> ChainCable {
    ChainCable::at_rest(props, n, &ends.0, &ends.1, ends.2, &Vector3::zeros()).unwrap()
}

/// The unit normal of the cable's vertical plane.
fn plane_normal(ends: &(Point3<f64>, Point3<f64>, f64)) -> Vector3<f64> {
    let d = ends.1 - ends.0;
    Vector3::new(-d.y, d.x, 0.0).normalize()
}

/// The share of a mode's motion out of the cable's plane.
fn out_of_plane_share(mode: &ChainMode, normal: &Vector3<f64>) -> f64 {
    mode.shape
        .iter()
        .map(|s| s.dot(normal).powi(2))
        .sum::<f64>()
        / mode.shape.iter().map(|s| s.norm_squared()).sum::<f64>()
}

/// The first `count` out-of-plane and in-plane mode frequencies, Hz.
fn transverse(c: &ChainCable, normal: &Vector3<f64>, count: usize) -> (Vec<f64>, Vec<f64>) {
    let modes = c.modes();
    let pick = |out: bool| {
        modes
            .iter()
            .filter(|m| (out_of_plane_share(m, normal) > 0.5) == out)
            .take(count)
            .map(|m| m.frequency_hz)
            .collect::<Vec<_>>()
    };
    (pick(true), pick(false))
}

#[test]
fn at_rest_the_chain_pulls_as_the_elastic_catenary_and_converges_at_second_order() {
    let catenary = rope(0.0).catenary();
    for ends in [level(), inclined()] {
        let (cabin, anchor, l0) = ends;
        let exact = catenary
            .force_on_attachment(&anchor, &cabin, l0, &SolverOptions::default(), None)
            .unwrap();
        let lower = exact.catenary.lower_end();
        let d = anchor - cabin;
        let across = Vector3::new(d.x, d.y, 0.0).normalize();
        let mut errors = Vec::new();
        for n in [8, 16, 32, 64] {
            let c = chain(rope(0.0), n, ends);
            let force = c.force_on_cabin_n();
            let error = (force - exact.force_n).norm() / exact.force_n.norm();
            // Every node on Irvine's curve: material point s = i·L0/n reaches the span
            // of a cable of length s carrying the catenary's lower-end tension.
            let shape = c
                .nodes_m()
                .enumerate()
                .map(|(i, p)| {
                    let at = catenary.span_of(lower, l0 * i as f64 / n as f64);
                    let on_curve = cabin + across * at.horizontal_m + Vector3::z() * at.vertical_m;
                    (p - on_curve).norm()
                })
                .fold(0.0, f64::max);
            let anchor_error =
                (c.force_on_anchor_n().norm() - exact.catenary.upper_end().magnitude_n()).abs()
                    / exact.catenary.upper_end().magnitude_n();
            println!(
                "span {:.1} m, n = {n:3}: cabin force {:.3e} rel, anchor tension {:.3e} rel, shape {:.3} µm",
                Span::between(&cabin, &anchor).chord_length_m(),
                error,
                anchor_error,
                shape * 1e6
            );
            assert!(anchor_error < 1.2 * error, "n = {n}");
            errors.push((error, shape));
        }
        // Halving the segments' length quarters both errors (second order).
        assert!(errors[3].0 < 1e-4, "{errors:?}");
        for pair in errors.windows(2) {
            let (coarse, fine) = (pair[0], pair[1]);
            let force_ratio = coarse.0 / fine.0;
            let shape_ratio = coarse.1 / fine.1;
            assert!(
                (3.5..4.5).contains(&force_ratio) && (3.5..4.5).contains(&shape_ratio),
                "ratios {force_ratio:.2}, {shape_ratio:.2}"
            );
        }
    }
}

/// The first symmetric in-plane root of Irvine's `tan(β/2) = β/2 − (4/λ²)(β/2)³`, by
/// bisection on β/2 ∈ (π/2, 3π/2), where the difference rises monotonically.
fn irvine_symmetric_beta(lambda2: f64) -> f64 {
    use std::f64::consts::PI;
    let g = |x: f64| x.tan() - x + 4.0 / lambda2 * x * x * x;
    let (mut lo, mut hi) = (PI / 2.0 + 1e-12, 1.5 * PI - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    lo + hi
}

#[test]
fn small_oscillations_match_the_taut_string_and_irvines_sag_correction() {
    let ends = level();
    let c = chain(rope(0.0), 128, ends);
    let span = 25.0;
    let mu = rope(0.0).mass_per_length_kg_per_m;
    let catenary = rope(0.0).catenary();
    let h = catenary
        .solve(
            Span::new(span, 0.0),
            ends.2,
            &SolverOptions::default(),
            None,
        )
        .unwrap()
        .horizontal_n;
    let string = |n: f64| n / (2.0 * span) * (h / mu).sqrt();
    let lambda2 = catenary.irvine_lambda_squared(Span::new(span, 0.0), h);
    let (out, inside) = transverse(&c, &plane_normal(&ends), 3);
    let symmetric =
        irvine_symmetric_beta(lambda2) / (std::f64::consts::TAU * span) * (h / mu).sqrt();
    println!(
        "H = {h:.1} N, λ² = {lambda2:.2}; out of plane {out:.4?} Hz against {:.4?}; in plane {inside:.4?} Hz against symmetric {symmetric:.4} and antisymmetric {:.4}",
        [string(1.0), string(2.0), string(3.0)],
        string(2.0)
    );
    for (k, f) in out.iter().enumerate() {
        let r = string(k as f64 + 1.0);
        assert!(
            (f / r - 1.0).abs() < 2e-3,
            "out-of-plane mode {}: {f} against {r}",
            k + 1
        );
    }
    // With λ² < 4π² the sag lifts the first symmetric mode above the first string mode
    // but not past the first antisymmetric one (the string's second).
    assert!(lambda2 < 4.0 * std::f64::consts::PI.powi(2));
    assert!(
        (inside[0] / symmetric - 1.0).abs() < 2e-3,
        "symmetric {} against {symmetric}",
        inside[0]
    );
    assert!(
        (inside[1] / string(2.0) - 1.0).abs() < 2e-3,
        "antisymmetric {}",
        inside[1]
    );
    assert!(inside[0] > 1.2 * string(1.0), "the sag's lift is not seen");
}

#[test]
fn the_inclined_cables_out_of_plane_modes_are_the_strings_at_the_mid_span_tension() {
    let ends = inclined();
    let c = chain(rope(0.0), 128, ends);
    let mu = rope(0.0).mass_per_length_kg_per_m;
    let chord = (ends.1 - ends.0).norm();
    let mid_tension = c.tensions_n().nth(64).unwrap();
    let (out, _) = transverse(&c, &plane_normal(&ends), 3);
    for (k, f) in out.iter().enumerate() {
        let r = (k as f64 + 1.0) / (2.0 * chord) * (mid_tension / mu).sqrt();
        println!(
            "inclined, out-of-plane mode {}: {f:.4} Hz against {r:.4} Hz",
            k + 1
        );
        assert!(
            (f / r - 1.0).abs() < 2e-3,
            "mode {}: {f} against {r}",
            k + 1
        );
    }
}

/// The segment count the plant uses.
const PLANT_SEGMENTS: usize = 16;

#[test]
fn sixteen_segments_put_the_first_three_transverse_modes_within_two_percent_of_the_converged_chain()
{
    for ends in [level(), inclined()] {
        let normal = plane_normal(&ends);
        let converged = transverse(&chain(rope(0.0), 128, ends), &normal, 3);
        for n in [4, 8, 12, PLANT_SEGMENTS, 24, 32, 64] {
            let (out, inside) = transverse(&chain(rope(0.0), n, ends), &normal, 3);
            let worst = out
                .iter()
                .zip(&converged.0)
                .chain(inside.iter().zip(&converged.1))
                .map(|(f, r)| (f / r - 1.0).abs())
                .fold(0.0, f64::max);
            println!(
                "n = {n:3}: worst of the first three transverse modes {:.3} % off",
                worst * 100.0
            );
            if n >= PLANT_SEGMENTS {
                assert!(worst < 0.02, "n = {n}: {worst}");
            }
            if n == 8 {
                // The count is not larger than it needs to be: half of it misses.
                assert!(worst > 0.02, "n = 8 already within 2 %: {worst}");
            }
        }
    }
}

/// The modal coordinate of a mode: the nodes' displacement from `rest` projected on
/// its shape.
fn modal(c: &ChainCable, rest: &[Point3<f64>], mode: &ChainMode) -> f64 {
    c.nodes_m()
        .skip(1)
        .zip(rest.iter().skip(1))
        .zip(&mode.shape)
        .map(|((p, r), s)| (p - r).dot(s))
        .sum()
}

#[test]
fn at_the_plants_step_a_plucked_cable_rings_at_its_first_mode_and_keeps_its_energy() {
    let ends = inclined();
    let mut c = chain(rope(0.0), PLANT_SEGMENTS, ends);
    let normal = plane_normal(&ends);
    let modes = c.modes();
    let first = modes
        .iter()
        .find(|m| out_of_plane_share(m, &normal) > 0.5)
        .unwrap()
        .clone();
    let rest: Vec<Point3<f64>> = c.nodes_m().collect();
    let energy_rest = c.kinetic_energy_j() + c.potential_energy_j();
    // Pluck in the first mode's shape, 5 mm at its largest.
    let scale = 5e-3 / first.shape.iter().map(|s| s.norm()).fold(0.0, f64::max);
    for (i, s) in first.shape.iter().enumerate() {
        c.displace_node(i + 1, &(s * scale), &Vector3::zeros());
    }
    let still = ChainEnds::still(ends.0, ends.1);
    let energy0 = c.kinetic_energy_j() + c.potential_energy_j();
    let h = 1e-3;
    let (mut crossings, mut first_crossing, mut last_crossing) = (0, 0.0, 0.0);
    let mut previous = modal(&c, &rest, &first);
    let amplitude0 = previous.abs();
    let mut peak_late: f64 = 0.0;
    let steps = 20_000;
    for k in 1..=steps {
        c.step(h, &still, ends.2, &Vector3::zeros());
        let q = modal(&c, &rest, &first);
        if q.signum() != previous.signum() {
            // Linear interpolation of the crossing.
            let t = (k as f64 - 1.0 + previous / (previous - q)) * h;
            if crossings == 0 {
                first_crossing = t;
            }
            last_crossing = t;
            crossings += 1;
        }
        if k > steps - 2000 {
            peak_late = peak_late.max(q.abs());
        }
        previous = q;
    }
    let measured_hz = (crossings - 1) as f64 / (2.0 * (last_crossing - first_crossing));
    let energy = c.kinetic_energy_j() + c.potential_energy_j();
    println!(
        "first out-of-plane mode {:.5} Hz, rings at {measured_hz:.5} Hz over 20 s; amplitude {:.5} of the pluck's; the pluck's energy {:.4e} J, {:.5} of it left",
        first.frequency_hz,
        peak_late / amplitude0,
        energy0 - energy_rest,
        (energy - energy_rest) / (energy0 - energy_rest)
    );
    assert!((measured_hz / first.frequency_hz - 1.0).abs() < 1e-3);
    // BDF2's own damping of a ~1 Hz mode at 1 ms steps is of order (ωh)³ a cycle.
    assert!(peak_late / amplitude0 > 0.99, "{}", peak_late / amplitude0);
    let left = (energy - energy_rest) / (energy0 - energy_rest);
    assert!((0.98..1.0 + 1e-6).contains(&left), "{left}");
}

#[test]
fn a_shaken_damped_cable_pulls_no_more_than_its_stiffness_allows_and_loses_energy_after() {
    let ends = inclined();
    let mut c = chain(rope(5e-3), PLANT_SEGMENTS, ends);
    let start = c.force_on_cabin_n();
    let rest = c.kinetic_energy_j() + c.potential_energy_j();
    // The most a quasi-static cable would add to its pull: its axial stiffness EA/L0
    // over the shake's amplitude √2 · 10 mm.
    let bound = rope(5e-3).axial_stiffness_n / ends.2 * 0.01 * 2f64.sqrt();
    let mut largest: f64 = 0.0;
    let mut energies = Vec::new();
    let mut late_mean = Vector3::zeros();
    let h = 1e-3;
    // Shake the cabin end at 2 Hz, ±10 mm in x and y, for 5 s, then hold it for 25 s.
    let w = std::f64::consts::TAU * 2.0;
    for k in 1..=30_000 {
        let t = k as f64 * h;
        let (s, v) = if t <= 5.0 {
            ((w * t).sin() * 0.01, (w * t).cos() * 0.01 * w)
        } else {
            (0.0, 0.0)
        };
        let ends_now = ChainEnds {
            cabin_m: ends.0 + Vector3::new(s, s, 0.0),
            cabin_m_per_s: Vector3::new(v, v, 0.0),
            anchor_m: ends.1,
            anchor_m_per_s: Vector3::zeros(),
        };
        c.step(h, &ends_now, ends.2, &Vector3::zeros());
        let f = c.force_on_cabin_n();
        assert!(f.iter().all(|v| v.is_finite()), "t = {t}: {f}");
        largest = largest.max((f - start).norm());
        if k % 5000 == 0 {
            energies.push(c.kinetic_energy_j() + c.potential_energy_j() - rest);
        }
        if k > 20_000 {
            late_mean += f / 10_000.0;
        }
    }
    println!(
        "pull {start:.3?} N at rest, {late_mean:.3?} N on average over the last 10 s; largest change while shaken {largest:.1} N (quasi-static bound {bound:.1} N); energy above rest every 5 s {energies:.4?} J"
    );
    assert!(largest < 1.5 * bound && largest > 0.5 * bound);
    // Held still, it never gains energy.
    assert!(
        energies[1..]
            .windows(2)
            .all(|e| e[1] <= e[0] * (1.0 + 1e-9)),
        "{energies:?}"
    );
}
