//! The closed loop's modes about a point of the track, measured on the twin rather than
//! derived from a model of it: the [`Batch`] (controller and plant) is copied, each of
//! six copies has its cabin displaced along one axis or turned about one, and all run on
//! beside an undisturbed copy. Everything else is the same in every copy (the track's
//! motion, the wind's and the tracker's random draws), so the differences of the cabin's
//! pose are the loop's response to the disturbance about the moving point — its
//! linearisation, with every delay, filter and saturation the tick has — and
//! [`modal::identify`] turns them into modes. A damping ratio below zero is a mode that
//! grows: the loop is unstable there.

use feedtrack_control::Pose;
use feedtrack_control::conditions::Fault;
use nalgebra::{DMatrix, Vector3};
use serde::Serialize;

use crate::modal::{self, ModalError, Mode};
use crate::{Batch, BatchTick};

/// How the modes are measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Probe {
    /// The cabin's displacement along each axis, m: small against the platform's stroke
    /// and the cabin's own errors (centimetres), large against the solvers' tolerances.
    pub translation_m: f64,
    /// Its turn about each axis, rad.
    pub rotation_rad: f64,
    /// How long each response is sampled, s (after `skip_s`).
    pub window_s: f64,
    /// The responses' sampling period, s (rounded to whole control periods).
    pub sample_s: f64,
    /// Left out at the response's start, s: the legs' and winches' servo transients,
    /// far faster than the cabin's modes. The first sample is one control period after
    /// it.
    pub skip_s: f64,
    /// The realisation's order (twice the oscillatory modes it can hold).
    pub order: usize,
}

/// Which loop is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loop {
    /// The controller runs: the loop as it observes.
    Closed,
    /// Every command holds: the cabin on its cables with the winches and legs standing.
    Open,
}

impl Default for Probe {
    fn default() -> Self {
        Probe {
            translation_m: 1e-3,
            rotation_rad: 1e-3,
            window_s: 4.0,
            sample_s: 0.01,
            skip_s: 0.05,
            order: 32,
        }
    }
}

/// Why the modes could not be measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StabilityError {
    /// A copy faulted while its response was followed: the disturbance was not small
    /// for this loop, or the loop diverged.
    #[error("copy {copy} faulted {after_s:.3} s after the kick: {fault}")]
    Faulted {
        /// 0 the undisturbed copy, 1–6 the disturbed ones.
        copy: usize,
        /// The controller's fault.
        fault: Fault,
        /// When, s after the kick.
        after_s: f64,
    },
    /// The track ended before the response did.
    #[error("the track ends before the response's window does")]
    TrackEnded,
    /// The run to the point faulted.
    #[error("the run faulted at {t_s:.3} s, before hour angle {hour_angle_deg}°: {fault}")]
    RunFaulted {
        /// The track's time, s.
        t_s: f64,
        /// The hour angle that was being run to, deg.
        hour_angle_deg: f64,
        /// The controller's fault.
        fault: Fault,
    },
    /// The points asked for do not rise along the track.
    #[error("the points' hour angles must rise, as the track's does: {0:?}")]
    NotRising(Vec<f64>),
    /// The responses could not be identified.
    #[error("identification: {0}")]
    Modal(#[from] ModalError),
}

/// The modes measured at one point of a track.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackPoint {
    /// The track's time, s.
    pub t_s: f64,
    /// The hour angle pointed at, deg.
    pub hour_angle_deg: f64,
    /// The modes with the loop open (every command held), by frequency.
    pub open_loop: Vec<Mode>,
    /// The modes of the closed loop, by frequency.
    pub closed_loop: Vec<Mode>,
}

/// The least damped of `modes` whose share is at least `min_share`.
pub fn least_damped(modes: &[Mode], min_share: f64) -> Option<Mode> {
    modes
        .iter()
        .filter(|m| m.share >= min_share)
        .min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio))
        .copied()
}

/// The modes of `batch` as it stands, by `probe`, with the loop closed or open
/// (`which`).
pub fn modes_at(batch: &Batch, probe: &Probe, which: Loop) -> Result<Vec<Mode>, StabilityError> {
    let dt = batch.period_s();
    let every = ((probe.sample_s / dt).round() as usize).max(1);
    let skip = (probe.skip_s / dt).round() as usize;
    let samples = ((probe.window_s / dt).round() as usize / every).max(1);
    let mut copies: Vec<Batch> = std::iter::repeat_with(|| batch.clone()).take(7).collect();
    for (axis, copy) in copies.iter_mut().skip(1).enumerate() {
        let mut translation = Vector3::zeros();
        let mut rotation = Vector3::zeros();
        if axis < 3 {
            translation[axis] = probe.translation_m;
        } else {
            rotation[axis - 3] = probe.rotation_rad;
        }
        copy.plant_mut().displace_cabin(&translation, &rotation);
    }
    let mut responses = vec![DMatrix::zeros(6, samples); 6];
    for tick in 0..skip + samples * every {
        for (i, copy) in copies.iter_mut().enumerate() {
            step(copy, which).map_err(|e| match e {
                Step::Faulted(fault) => StabilityError::Faulted {
                    copy: i,
                    fault,
                    after_s: (tick + 1) as f64 * dt,
                },
                Step::Ended => StabilityError::TrackEnded,
            })?;
        }
        if tick < skip || !(tick - skip).is_multiple_of(every) {
            continue;
        }
        let column = (tick - skip) / every;
        let base = copies[0].plant().cabin_true();
        for (j, copy) in copies.iter().skip(1).enumerate() {
            let d = difference(&copy.plant().cabin_true(), &base);
            let scale = if j < 3 {
                probe.translation_m
            } else {
                probe.rotation_rad
            };
            for (row, value) in d.iter().enumerate() {
                responses[j][(row, column)] = value / scale;
            }
        }
    }
    Ok(modal::identify(&responses, every as f64 * dt, probe.order)?)
}

/// The modes, open and closed loop, at each of the hour angles `at_deg` (rising, as the
/// track's), `batch` run on from where it stands to each in turn; `done` is told how
/// many points are measured.
pub fn along_track(
    mut batch: Batch,
    at_deg: &[f64],
    probe: &Probe,
    mut done: impl FnMut(usize),
) -> Result<Vec<TrackPoint>, StabilityError> {
    if at_deg.iter().any(|h| !h.is_finite()) || at_deg.windows(2).any(|w| w[1] <= w[0]) {
        return Err(StabilityError::NotRising(at_deg.to_vec()));
    }
    let mut points = Vec::with_capacity(at_deg.len());
    for &h in at_deg {
        loop {
            let t = batch.t_s();
            let here = batch
                .controller()
                .track()
                .hour_angle_at(t.max(0.0))
                .to_degrees();
            if t >= 0.0 && here >= h {
                break;
            }
            match step(&mut batch, Loop::Closed) {
                Ok(()) => {}
                Err(Step::Ended) => return Err(StabilityError::TrackEnded),
                Err(Step::Faulted(fault)) => {
                    return Err(StabilityError::RunFaulted {
                        t_s: t,
                        hour_angle_deg: h,
                        fault,
                    });
                }
            }
        }
        let t_s = batch.t_s();
        points.push(TrackPoint {
            t_s,
            hour_angle_deg: batch.controller().track().hour_angle_at(t_s).to_degrees(),
            open_loop: modes_at(&batch, probe, Loop::Open)?,
            closed_loop: modes_at(&batch, probe, Loop::Closed)?,
        });
        done(points.len());
    }
    Ok(points)
}

enum Step {
    Faulted(Fault),
    Ended,
}

/// One control period of `batch`: a tick of the loop, or with the loop open the plant
/// alone, its commands held.
fn step(batch: &mut Batch, which: Loop) -> Result<(), Step> {
    if which == Loop::Open {
        let dt = batch.period_s();
        batch.plant_mut().step(dt);
        return Ok(());
    }
    match batch.tick() {
        BatchTick::Settling(_) | BatchTick::Tracking(_) => Ok(()),
        BatchTick::Faulted(fault) => Err(Step::Faulted(fault)),
        BatchTick::Done => Err(Step::Ended),
    }
}

/// `pose` less `base`: the translation (m) and the rotation vector of `pose` relative to
/// `base` in global axes (rad).
fn difference(pose: &Pose, base: &Pose) -> [f64; 6] {
    let t = pose.translation.vector - base.translation.vector;
    let r = (pose.rotation * base.rotation.inverse()).scaled_axis();
    [t.x, t.y, t.z, r.x, r.y, r.z]
}
