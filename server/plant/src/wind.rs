//! Wind: a mean horizontal flow plus turbulence, and the drag it puts on the cabin and
//! on the cables.
//!
//! Turbulence is one first-order Gauss–Markov process per component with time constant
//! `T = L/U` (the integral length scale over the mean speed): the one-sided spectrum
//! `S(f) = 4σ²T/(1 + (2πfT)²)`, the low-order form of the Dryden longitudinal
//! spectrum. It is updated exactly at each step, `u ← φu + σ√(1−φ²)·n`, `φ = e^{−h/T}`.
//! The field is taken uniform over the cabin and the cables (their 25 m is comparable
//! with `L`, so this overstates the coherence and errs on the side of more load).
//! Drag is quadratic in the velocity relative to the body, so it also damps the cabin.
//! Cable drag uses the wind's component normal to each chord over the chord length;
//! half of it goes to the cabin end and half to the tower (where it does nothing); the
//! small change of the catenary's shape it causes out of its plane is not modelled.

use nalgebra::Vector3;

use crate::config::WindConfig;
use crate::rng::Rng;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Wind {
    config: WindConfig,
    rng: Rng,
    turbulence: Vector3<f64>,
}

impl Wind {
    pub(crate) fn new(config: &WindConfig, rng: Rng) -> Self {
        let mut wind = Wind {
            config: *config,
            rng,
            turbulence: Vector3::zeros(),
        };
        // Start on the stationary distribution, not at zero.
        let sigma = wind.sigmas();
        for i in 0..3 {
            wind.turbulence[i] = sigma[i] * wind.rng.normal();
        }
        wind
    }

    fn sigmas(&self) -> Vector3<f64> {
        let s = self.config.turbulence_intensity * self.config.mean_speed_m_per_s;
        Vector3::new(s, s, 0.5 * s)
    }

    /// Advances the turbulence by `h` (s).
    pub(crate) fn step(&mut self, h: f64) {
        let sigma = self.sigmas();
        if sigma.x == 0.0 {
            return;
        }
        let t = self.config.length_scale_m / self.config.mean_speed_m_per_s;
        let phi = (-h / t).exp();
        let kick = (1.0 - phi * phi).sqrt();
        for i in 0..3 {
            self.turbulence[i] = phi * self.turbulence[i] + sigma[i] * kick * self.rng.normal();
        }
    }

    /// The mean wind, global, m/s.
    pub(crate) fn mean(&self) -> Vector3<f64> {
        let (s, c) = self.config.direction_rad.sin_cos();
        Vector3::new(c, s, 0.0) * self.config.mean_speed_m_per_s
    }

    /// The wind at time `t_s`, global, m/s: mean, gust and turbulence. The turbulence is
    /// taken along and across the mean direction.
    pub(crate) fn velocity(&self, t_s: f64) -> Vector3<f64> {
        let (s, c) = self.config.direction_rad.sin_cos();
        let along = Vector3::new(c, s, 0.0);
        let across = Vector3::new(-s, c, 0.0);
        let gust = self.config.gust.map_or(0.0, |g| {
            let x = (t_s - g.start_s) / g.duration_s;
            if (0.0..=1.0).contains(&x) {
                0.5 * g.peak_m_per_s * (1.0 - (std::f64::consts::TAU * x).cos())
            } else {
                0.0
            }
        });
        along * (self.config.mean_speed_m_per_s + gust + self.turbulence.x)
            + across * self.turbulence.y
            + Vector3::z() * self.turbulence.z
    }

    /// Drag on the cabin moving at `cabin_velocity` in wind `wind`, global, N.
    pub(crate) fn cabin_drag(
        &self,
        wind: &Vector3<f64>,
        cabin_velocity: &Vector3<f64>,
    ) -> Vector3<f64> {
        let c = &self.config;
        let rel = wind - cabin_velocity;
        let q = 0.5 * c.air_density_kg_per_m3;
        let horizontal = Vector3::new(rel.x, rel.y, 0.0);
        horizontal * (q * c.cabin_drag_horizontal * c.cabin_area_horizontal_m2 * horizontal.norm())
            + Vector3::z()
                * (q * c.cabin_drag_vertical * c.cabin_area_vertical_m2 * rel.z * rel.z.abs())
    }

    /// The cabin-end share (half) of the drag on a cable with chord `chord` (m,
    /// attachment to anchor), global, N.
    pub(crate) fn cable_drag_at_cabin(
        &self,
        wind: &Vector3<f64>,
        chord: &Vector3<f64>,
    ) -> Vector3<f64> {
        let c = &self.config;
        let length = chord.norm();
        let u = chord / length;
        let normal = wind - u * wind.dot(&u);
        normal
            * (0.25
                * c.air_density_kg_per_m3
                * c.cable_drag
                * c.cable_diameter_m
                * length
                * normal.norm())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turbulence_has_the_configured_spread_and_correlation_time() {
        let config = WindConfig::fifty_metre_model();
        let mut w = Wind::new(&config, Rng::new(3, 9));
        let h = 0.05;
        let n = 400_000;
        let t_corr = config.length_scale_m / config.mean_speed_m_per_s;
        let lag = (t_corr / h).round() as usize;
        let mut xs = Vec::with_capacity(n);
        for _ in 0..n {
            w.step(h);
            xs.push(w.velocity(0.0).x - config.mean_speed_m_per_s);
        }
        let var = xs.iter().map(|x| x * x).sum::<f64>() / n as f64;
        let sigma = config.turbulence_intensity * config.mean_speed_m_per_s;
        // 20 000 s of record is ~1200 correlation times: a few per cent of scatter.
        assert!(
            (var.sqrt() / sigma - 1.0).abs() < 0.08,
            "σ {} vs {sigma}",
            var.sqrt()
        );
        let cov = xs.windows(lag + 1).map(|p| p[0] * p[lag]).sum::<f64>() / (n - lag) as f64;
        let rho = cov / var;
        assert!((rho - (-1.0f64).exp()).abs() < 0.08, "ρ(T) = {rho}");
    }

    #[test]
    fn drag_at_the_papers_wind_is_a_fraction_of_a_newton() {
        let w = Wind::new(&WindConfig::fifty_metre_model(), Rng::new(1, 1));
        let f = w.cabin_drag(&w.mean(), &Vector3::zeros());
        // ½·1.225·1.2²·0.5·0.393 = 0.173 N.
        assert!((f.norm() - 0.1732).abs() < 1e-3, "{f}");
        let chord = Vector3::new(-22.0, 0.0, 14.0);
        let across = Vector3::new(0.0, 1.2, 0.0);
        let g = w.cable_drag_at_cabin(&across, &chord);
        // ¼·1.225·1.2·0.01042·26.08·1.44 = 0.144 N.
        assert!((g.norm() - 0.1437).abs() < 1e-3, "{g}");
    }
}
