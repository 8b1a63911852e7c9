//! Seeded Gaussian samples without a dependency: splitmix64 for uniforms, Box–Muller
//! for the normal. The same seed gives the same samples on every machine, so a test's
//! noise, and the figures measured from it, repeat exactly.

use std::f64::consts::TAU;

/// A stream of standard normal samples from a seed.
#[derive(Debug, Clone)]
pub struct SeededGaussian(u64);

impl SeededGaussian {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        SeededGaussian(seed)
    }

    /// A uniform sample in (0, 1), never 0 (its logarithm is taken).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample (mean 0, standard deviation 1).
    pub fn sample(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }
}

/// The population standard deviation of `xs`.
pub fn std_dev(xs: &[f64]) -> f64 {
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_samples_are_standard_normal_and_repeat_with_their_seed() {
        let n = 200_000;
        let xs: Vec<f64> = {
            let mut g = SeededGaussian::new(7);
            (0..n).map(|_| g.sample()).collect()
        };
        // The sample mean's standard error is 1/√n ≈ 0.0022: 5 of them.
        let mean = xs.iter().sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.011, "mean {mean}");
        // The sample standard deviation's standard error is 1/√(2n) ≈ 0.0016.
        assert!((std_dev(&xs) - 1.0).abs() < 0.008, "std {}", std_dev(&xs));
        // Within one σ: 68.27 %, with a standard error of 0.1 %.
        let inside = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / n as f64;
        assert!((inside - 0.6827).abs() < 0.005, "{inside}");
        let mut again = SeededGaussian::new(7);
        assert!(xs.iter().take(100).all(|x| *x == again.sample()));
        let mut other = SeededGaussian::new(8);
        assert_ne!(xs[0], other.sample());
    }

    #[test]
    fn the_uniforms_stay_inside_the_open_interval() {
        let mut g = SeededGaussian::new(0);
        assert!(
            (0..100_000)
                .map(|_| g.uniform())
                .all(|u| u > 0.0 && u < 1.0)
        );
    }
}
