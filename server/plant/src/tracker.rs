//! The laser tracker: samples of the true cabin pose at a fixed rate, with noise,
//! latency and drop-outs.
//!
//! Sample `n` is taken at exactly `n / rate` s (the tracker's own clock, assumed
//! synchronised with the controller's), from the cabin pose interpolated within the
//! integration step that contains it. Position noise is split by the line of sight from
//! the station: `σ_lateral = (angular accuracy)·range` in the two directions across it,
//! `σ_range` along it. Orientation noise is a small rotation with independent normal
//! components of `σ_angle` in the cabin frame. Beyond the tracker's rated range every
//! σ grows with the square of the range over the rated one: the data sheet gives no
//! figure outside it, and a quadratic growth (the angular error times a lever that grows
//! as the return signal weakens) is an assumption that makes leaving the range costly,
//! not a calibration. A sample becomes available `latency` s after it was taken; a lost
//! one never does.

use feedtrack_control::Pose;
use feedtrack_control::controller::CabinSample;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

use crate::config::TrackerConfig;
use crate::faults::Effects;
use crate::rng::Rng;

/// Samples in flight; enough for 190 ms of latency at 330 Hz.
const QUEUE: usize = 64;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Tracker {
    config: TrackerConfig,
    noise: Rng,
    dropouts: Rng,
    /// The injected noise bursts' own source, so a burst does not shift the others.
    burst: Rng,
    next: u64,
    queue: [Option<CabinSample>; QUEUE],
    head: usize,
    len: usize,
    /// Samples taken, lost (for tests and statistics).
    pub(crate) taken: u64,
    pub(crate) lost: u64,
}

impl Tracker {
    pub(crate) fn new(config: &TrackerConfig, noise: Rng, dropouts: Rng, burst: Rng) -> Self {
        Tracker {
            config: *config,
            noise,
            dropouts,
            burst,
            next: 0,
            queue: [None; QUEUE],
            head: 0,
            len: 0,
            taken: 0,
            lost: 0,
        }
    }

    /// Largest latency the queue holds at `rate_hz`, s.
    pub(crate) fn max_latency_s(rate_hz: f64) -> f64 {
        (QUEUE - 2) as f64 / rate_hz
    }

    /// Takes every sample due in `(t0, t1]` from the poses at the two ends of the step,
    /// under the injected faults `effects`.
    pub(crate) fn observe(
        &mut self,
        t0: f64,
        pose0: &Pose,
        t1: f64,
        pose1: &Pose,
        effects: &Effects,
    ) {
        loop {
            let ts = self.next as f64 / self.config.rate_hz;
            if ts > t1 {
                return;
            }
            self.next += 1;
            let s = if t1 > t0 {
                ((ts - t0) / (t1 - t0)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let truth = Pose::from_parts(
                Translation3::from(pose0.translation.vector.lerp(&pose1.translation.vector, s)),
                pose0.rotation.nlerp(&pose1.rotation, s),
            );
            let mut measured = self.measure(&truth);
            if effects.tracker_sigma_m > 0.0 || effects.tracker_sigma_rad > 0.0 {
                let n: [f64; 6] = std::array::from_fn(|_| self.burst.normal());
                measured.translation.vector +=
                    Vector3::new(n[0], n[1], n[2]) * effects.tracker_sigma_m;
                measured.rotation *= UnitQuaternion::from_scaled_axis(
                    Vector3::new(n[3], n[4], n[5]) * effects.tracker_sigma_rad,
                );
            }
            self.taken += 1;
            // The drop-out draw is made even while blocked, so the random drop-outs
            // after a blocked interval are those of a run without it.
            let dropped = self.dropouts.uniform() < self.config.dropout_probability;
            if dropped || effects.tracker_blocked {
                self.lost += 1;
                continue;
            }
            if self.len == QUEUE {
                // Latency beyond the queue is refused by validation; drop the oldest.
                self.head = (self.head + 1) % QUEUE;
                self.len -= 1;
            }
            self.queue[(self.head + self.len) % QUEUE] = Some(CabinSample {
                t_s: ts,
                pose: measured,
            });
            self.len += 1;
        }
    }

    fn measure(&mut self, truth: &Pose) -> Pose {
        let c = &self.config;
        let p = truth.translation.vector;
        let sight = p - c.station_m.coords;
        let range = sight.norm();
        let along = sight / range;
        // Any two unit vectors across the line of sight will do.
        let helper = if along.z.abs() < 0.9 {
            Vector3::z()
        } else {
            Vector3::x()
        };
        let across1 = along.cross(&helper).normalize();
        let across2 = along.cross(&across1);
        let beyond = (range / c.rated_range_m).max(1.0).powi(2);
        let lateral = c.lateral_sigma_per_m * range * beyond;
        let n: [f64; 6] = std::array::from_fn(|_| self.noise.normal());
        let dp = across1 * (lateral * n[0])
            + across2 * (lateral * n[1])
            + along * (c.range_sigma_m * beyond * n[2]);
        let dr = Vector3::new(n[3], n[4], n[5]) * (c.angle_sigma_rad * beyond);
        Pose::from_parts(
            Translation3::from(p + dp),
            truth.rotation * UnitQuaternion::from_scaled_axis(dr),
        )
    }

    /// The newest sample delivered by `t_s`, dropping older ones.
    pub(crate) fn take(&mut self, t_s: f64) -> Option<CabinSample> {
        let mut newest = None;
        // A little slack so that a delivery time equal to the step's end in exact
        // arithmetic is not missed by rounding.
        let due = t_s + 1e-9;
        while self.len > 0 {
            let s = self.queue[self.head].expect("queued samples are present");
            if s.t_s + self.config.latency_s > due {
                break;
            }
            newest = Some(s);
            self.queue[self.head] = None;
            self.head = (self.head + 1) % QUEUE;
            self.len -= 1;
        }
        newest
    }
}
