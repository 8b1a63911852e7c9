//! Measures the tracking differentiator's noise and lag for several filter factors h0
//! at the laser tracker's 330 Hz, to choose the defaults documented in `td.rs`.
//!
//! `cargo run --release -p feedtrack-control --example td_noise`

use feedtrack_control::td::{SerialTd, TdParams};
use feedtrack_testkit::gauss::{SeededGaussian, std_dev};

fn main() {
    let h = 1.0 / 330.0;
    let sigma = 1e-5;
    let n = 40_000;
    let skip = 2_000;
    let mut noise = SeededGaussian::new(7);
    let samples: Vec<f64> = (0..n).map(|_| 0.737 + sigma * noise.sample()).collect();
    let fd: Vec<f64> = samples
        .windows(2)
        .skip(skip)
        .map(|w| (w[1] - w[0]) / h)
        .collect();
    println!(
        "backward difference: velocity noise {:.3} mm/s",
        std_dev(&fd) * 1e3
    );

    for k in [1.0, 2.0, 3.0, 4.0, 5.0, 10.0] {
        let first = TdParams::new(h, k * h, 25.0).unwrap();
        let second = TdParams::new(h, k * h, 250.0).unwrap();

        let mut td = SerialTd::new(first, second).unwrap();
        let (mut v, mut a) = (Vec::new(), Vec::new());
        for (i, &r) in samples.iter().enumerate() {
            let d = td.update(r).unwrap();
            if i >= skip {
                v.push(d.velocity);
                a.push(d.acceleration);
            }
        }

        // Lag behind a 10 mm/s ramp, in the linear region: value and velocity.
        let mut td = SerialTd::new(first, second).unwrap();
        let speed = 0.01;
        let mut last = Default::default();
        for i in 0..4_000 {
            last = td.update(0.737 + speed * i as f64 * h).unwrap();
        }
        let t_end = 3_999.0 * h;
        let value_lag = (0.737 + speed * t_end - last.value) / speed;

        // Velocity error on a 20 mm, 0.2 Hz sway with the same noise.
        let w = std::f64::consts::TAU * 0.2;
        let mut td = SerialTd::new(first, second).unwrap();
        let mut noise = SeededGaussian::new(11);
        let mut sq = 0.0;
        let mut count = 0;
        for i in 0..n {
            let t = i as f64 * h;
            let r = 0.737 + 0.02 * (w * t).sin() + sigma * noise.sample();
            let d = td.update(r).unwrap();
            if i >= skip {
                // The state after sample i estimates the derivative at t + h.
                let truth = 0.02 * w * (w * (t + h)).cos();
                sq += (d.velocity - truth).powi(2);
                count += 1;
            }
        }
        println!(
            "h0 = {k:>2}h: velocity noise {:.3} mm/s, acceleration noise {:.4} m/s², \
             ramp lag {:.1} ms ({:.1} h), sway velocity error RMS {:.3} mm/s",
            std_dev(&v) * 1e3,
            std_dev(&a),
            value_lag * 1e3,
            value_lag / h,
            (sq / count as f64).sqrt() * 1e3,
        );
    }
}
