//! The modes of a linear system from its sampled free responses, by the eigensystem
//! realization algorithm (Juang and Pappa, 1985): the responses to `m` initial
//! disturbances, each `p` outputs, are the Markov parameters `Y_k = C·A^k·B` of a
//! discrete system; the block Hankel matrix of `Y_k` factors by its singular value
//! decomposition into a realisation `(A, B, C)` of the chosen order, and the
//! eigenvalues of `A` are the modes. Nothing here knows what made the responses: the
//! same code identifies a synthetic sum of damped sinusoids in the tests and the
//! controller and plant in [`crate::stability`].

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// One identified oscillatory mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Fraction of critical damping; negative for a mode that grows.
    pub damping_ratio: f64,
    /// The mode's amplitude in the responses, `‖C·φ‖·‖ψᴴ·B‖ / |ψᴴ·φ|` (its output and
    /// disturbance shapes, right and left eigenvectors φ and ψ), over the largest mode's:
    /// 1 for the largest, near 0 for a mode the realisation needs only to fit noise.
    pub share: f64,
}

/// Why responses could not be identified.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModalError {
    /// No responses, or responses of different shapes.
    #[error("the responses must be at least one, all of the same outputs and samples")]
    Shape,
    /// Too few samples for the Hankel matrix the order needs.
    #[error("{samples} samples are too few for order {order}: at least {needed}")]
    TooShort {
        /// Samples per response.
        samples: usize,
        /// The order asked.
        order: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A response holds a value that is not finite, or the sampling period is not a
    /// positive number.
    #[error("a response value or the sampling period is not a finite (positive) number")]
    NotFinite,
    /// The order asked is zero.
    #[error("the realisation's order must be at least 1")]
    ZeroOrder,
    /// The responses are zero (or too small to carry the order asked).
    #[error("the responses carry fewer than {order} independent directions")]
    Degenerate {
        /// The order asked.
        order: usize,
    },
}

/// The modes of the free responses `responses` (one matrix per disturbance, outputs ×
/// samples, sampled every `sample_s`), from a realisation of `order` states, sorted by
/// frequency: one per complex pair, and each real eigenvalue that grows by more than
/// 10 % over the responses' length (a divergence that does not oscillate: damping ratio
/// −1). Real eigenvalues that decay or hold are left out: a response holds no
/// oscillation there to identify, and an integrator's eigenvalue sits at 1.
pub fn identify(
    responses: &[DMatrix<f64>],
    sample_s: f64,
    order: usize,
) -> Result<Vec<Mode>, ModalError> {
    let first = responses.first().ok_or(ModalError::Shape)?;
    let (p, samples) = first.shape();
    let m = responses.len();
    if p == 0 || responses.iter().any(|r| r.shape() != (p, samples)) {
        return Err(ModalError::Shape);
    }
    if !(sample_s.is_finite() && sample_s > 0.0)
        || responses.iter().any(|r| r.iter().any(|v| !v.is_finite()))
    {
        return Err(ModalError::NotFinite);
    }
    // Block rows enough for three times the order (more fit noise no better on
    // simulated responses, and the cost grows with their square); columns the rest of
    // the samples.
    if order == 0 {
        return Err(ModalError::ZeroOrder);
    }
    let rows = (3 * order).div_ceil(p);
    let needed = rows + order.div_ceil(m);
    if samples < needed {
        return Err(ModalError::TooShort {
            samples,
            order,
            needed,
        });
    }
    // The shifted matrix reads sample rows + cols − 1 at most: the last one.
    let cols = samples - rows;
    let markov = |k: usize, i: usize, j: usize| responses[j][(i, k)];
    let h0 = DMatrix::from_fn(rows * p, cols * m, |r, c| {
        markov(r / p + c / m, r % p, c % m)
    });
    let h1 = DMatrix::from_fn(rows * p, cols * m, |r, c| {
        markov(r / p + c / m + 1, r % p, c % m)
    });
    let svd = h0.svd(true, true);
    let (u, v_t) = (svd.u.expect("asked for U"), svd.v_t.expect("asked for Vᵀ"));
    // The singular values largest first, whatever order the decomposition gives them in.
    let mut by_size: Vec<usize> = (0..svd.singular_values.len()).collect();
    by_size.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let largest = svd.singular_values[by_size[0]];
    let kept = &by_size[..order.min(by_size.len())];
    if kept.len() < order
        || kept
            .iter()
            .any(|&i| svd.singular_values[i].is_nan() || svd.singular_values[i] <= largest * 1e-13)
    {
        return Err(ModalError::Degenerate { order });
    }
    let un = DMatrix::from_fn(rows * p, order, |r, c| u[(r, kept[c])]);
    let vn_t = DMatrix::from_fn(order, cols * m, |r, c| v_t[(kept[r], c)]);
    let root = DVector::from_fn(order, |i, _| svd.singular_values[kept[i]].sqrt());
    let inv_root = root.map(|r| 1.0 / r);
    // A = Σ^-½ Uᵀ H1 V Σ^-½, C = the first block row of U Σ^½, B = the first block
    // column of Σ^½ Vᵀ.
    let a = DMatrix::from_diagonal(&inv_root)
        * un.transpose()
        * &h1
        * vn_t.transpose()
        * DMatrix::from_diagonal(&inv_root);
    let c = un.rows(0, p) * DMatrix::from_diagonal(&root);
    let b = DMatrix::from_diagonal(&root) * vn_t.columns(0, m);
    let eigenvalues = a.complex_eigenvalues();
    let ac = a.map(|x| Complex::new(x, 0.0));
    let (cc, bc) = (
        c.map(|x| Complex::new(x, 0.0)),
        b.map(|x| Complex::new(x, 0.0)),
    );
    let growth_limit = 1.1f64.powf(1.0 / samples as f64);
    let mut modes: Vec<(Mode, f64)> = eigenvalues
        .iter()
        .filter(|z| z.im > 0.0 || (z.im == 0.0 && z.norm() > growth_limit))
        .map(|z| {
            let s = z.ln() / sample_s;
            let omega = s.norm();
            let (phi, psi) = eigenvectors(&ac, *z);
            let norm = psi.dotc(&phi).norm().max(f64::MIN_POSITIVE);
            let amplitude = (&cc * &phi).norm() * (bc.adjoint() * &psi).norm() / norm;
            (
                Mode {
                    frequency_hz: omega / std::f64::consts::TAU,
                    damping_ratio: -s.re / omega,
                    share: 0.0,
                },
                amplitude,
            )
        })
        .collect();
    let top = modes.iter().map(|(_, a)| *a).fold(0.0, f64::max);
    for (mode, amplitude) in &mut modes {
        mode.share = if top > 0.0 { *amplitude / top } else { 0.0 };
    }
    let mut modes: Vec<Mode> = modes.into_iter().map(|(m, _)| m).collect();
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(modes)
}

/// The right and left eigenvectors of `a` for its eigenvalue `z`, by three steps of
/// inverse iteration each (the shift is the eigenvalue itself, nudged off it so the
/// solve stays regular).
fn eigenvectors(
    a: &DMatrix<Complex<f64>>,
    z: Complex<f64>,
) -> (DVector<Complex<f64>>, DVector<Complex<f64>>) {
    let n = a.nrows();
    let shift = z * Complex::new(1.0 + 1e-10, 1e-10);
    let shifted = a - DMatrix::from_diagonal_element(n, n, shift);
    let iterate = |m: &DMatrix<Complex<f64>>| {
        let lu = m.clone().lu();
        let mut x = DVector::from_element(n, Complex::new(1.0, 0.3));
        for _ in 0..3 {
            x = lu.solve(&x).unwrap_or(x);
            let norm = x.norm();
            if norm > 0.0 {
                x /= Complex::new(norm, 0.0);
            }
        }
        x
    };
    (iterate(&shifted), iterate(&shifted.adjoint()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free responses of a system with the given modes (frequency, damping ratio) to two
    /// disturbances, seen on three outputs: each mode a complex pair whose response on
    /// output `i` to disturbance `j` is `2·Re(a·c_i·b_j·λ^k)`, its output and disturbance
    /// shapes `c` and `b` of different phases for every mode and of the same sizes, and
    /// its amplitude `a` halving from mode to mode (so its share is 1, ½, ¼, …), plus
    /// uniform noise of `noise`.
    fn responses(modes: &[(f64, f64)], samples: usize, dt: f64, noise: f64) -> Vec<DMatrix<f64>> {
        let mut seed = 7u64;
        let mut uniform = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let lambda: Vec<Complex<f64>> = modes
            .iter()
            .map(|&(f, zeta)| {
                let omega = std::f64::consts::TAU * f;
                let s = Complex::new(-zeta * omega, omega * (1.0 - zeta * zeta).sqrt());
                (s * dt).exp()
            })
            .collect();
        let shape = |n: usize, i: usize| {
            Complex::from_polar(1.0 + 0.3 * i as f64, 0.7 * (n + 1) as f64 * (i + 1) as f64)
        };
        (0..2)
            .map(|j| {
                DMatrix::from_fn(3, samples, |i, k| {
                    lambda
                        .iter()
                        .enumerate()
                        .map(|(n, l)| {
                            let amplitude = 0.5f64.powi(n as i32);
                            2.0 * amplitude * (shape(n, i) * shape(n + 5, j) * l.powu(k as u32)).re
                        })
                        .sum::<f64>()
                })
                .map(|v: f64| v + noise * uniform())
            })
            .collect()
    }

    #[test]
    fn the_modes_of_exact_responses_are_found_to_rounding() {
        let truth = [(1.2, 0.03), (2.9, 0.008), (4.4, -0.01)];
        let modes = identify(&responses(&truth, 300, 0.01, 0.0), 0.01, 6).unwrap();
        assert_eq!(modes.len(), 3, "{modes:?}");
        for (n, (mode, (f, zeta))) in modes.iter().zip(truth).enumerate() {
            assert!((mode.frequency_hz - f).abs() < 1e-9 * f, "{mode:?} vs {f}");
            assert!(
                (mode.damping_ratio - zeta).abs() < 1e-9,
                "{mode:?} vs {zeta}"
            );
            // Each mode's amplitude is half the one before's: so are the shares.
            let share = 0.5f64.powi(n as i32);
            assert!(
                (mode.share - share).abs() < 1e-6,
                "{mode:?} vs share {share}"
            );
        }
        // The growing mode is told apart from the decaying ones by its sign.
        assert!(modes[2].damping_ratio < 0.0);
    }

    #[test]
    fn a_divergence_that_does_not_oscillate_is_a_mode_of_damping_minus_one() {
        // A mode of 1.5 Hz, 2 %, and on every output and disturbance a growth e^(σt),
        // σ = 0.4 /s: 1.49 times over the 1 s of responses.
        let (dt, sigma) = (0.01, 0.4);
        let mut responses = responses(&[(1.5, 0.02)], 100, dt, 0.0);
        for (j, r) in responses.iter_mut().enumerate() {
            for ((i, k), v) in r.iter_mut().enumerate().map(|(x, v)| ((x % 3, x / 3), v)) {
                *v +=
                    (1.0 + 0.2 * i as f64) * (1.0 + 0.3 * j as f64) * (sigma * k as f64 * dt).exp();
            }
        }
        let modes = identify(&responses, dt, 3).unwrap();
        assert_eq!(modes.len(), 2, "{modes:?}");
        let divergence = modes[0];
        assert!(
            (divergence.damping_ratio + 1.0).abs() < 1e-9,
            "{divergence:?}"
        );
        let rate = divergence.frequency_hz * std::f64::consts::TAU;
        assert!((rate - sigma).abs() < 1e-9, "{divergence:?}");
        assert!((modes[1].frequency_hz - 1.5).abs() < 1e-9, "{modes:?}");
    }

    #[test]
    fn an_order_above_the_systems_fits_noise_with_modes_of_small_share() {
        let truth = [(0.8, 0.05), (3.1, 0.02)];
        let modes = identify(&responses(&truth, 400, 0.01, 1e-7), 0.01, 12).unwrap();
        let strong: Vec<&Mode> = modes.iter().filter(|m| m.share > 1e-3).collect();
        assert_eq!(strong.len(), 2, "{modes:?}");
        for (mode, (f, zeta)) in strong.iter().zip(truth) {
            assert!((mode.frequency_hz - f).abs() < 1e-5 * f, "{mode:?} vs {f}");
            assert!(
                (mode.damping_ratio - zeta).abs() < 1e-5,
                "{mode:?} vs {zeta}"
            );
        }
    }

    #[test]
    fn bad_responses_are_refused_with_the_reason() {
        let good = responses(&[(1.0, 0.02)], 100, 0.01, 0.0);
        assert_eq!(identify(&[], 0.01, 2), Err(ModalError::Shape));
        let mut ragged = good.clone();
        ragged[1] = DMatrix::zeros(3, 99);
        assert_eq!(identify(&ragged, 0.01, 2), Err(ModalError::Shape));
        let mut nan = good.clone();
        nan[0][(1, 5)] = f64::NAN;
        assert_eq!(identify(&nan, 0.01, 2), Err(ModalError::NotFinite));
        assert_eq!(identify(&good, 0.0, 2), Err(ModalError::NotFinite));
        assert!(matches!(
            identify(
                &good[..1]
                    .iter()
                    .map(|r| r.columns(0, 4).into_owned())
                    .collect::<Vec<_>>(),
                0.01,
                6
            ),
            Err(ModalError::TooShort { .. })
        ));
        assert_eq!(identify(&good, 0.01, 0), Err(ModalError::ZeroOrder));
        let zeros = vec![DMatrix::zeros(3, 100); 2];
        assert_eq!(
            identify(&zeros, 0.01, 2),
            Err(ModalError::Degenerate { order: 2 })
        );
    }
}
