//! What `feedtrack simulate` leaves in its output folder: `report.json`,
//! `telemetry.csv`, SVG plots of the errors over time, and `timing.json`. The first
//! three are the run's results, the same to the byte for the same profile, settings and
//! seed; the wall-clock time and the speed, which are the machine's, are kept apart in
//! `timing.json` so that a results file can be compared byte for byte. Files are written under
//! temporary names and renamed only when the whole run has succeeded, so a failed run
//! leaves nothing that looks like a result.

use std::path::{Path, PathBuf};

use anyhow::Context;
use feedtrack_control::frames::axis_angle_between;
use feedtrack_control::telemetry::TelemetrySample;
use serde::Serialize;

use super::svg::{PALETTE, Plot, Reference, Series};
use super::{RunSettings, RunSummary};

/// The paper's specification (§6): feed RMS position error, mm.
pub const SPEC_POSITION_MM: f64 = 4.0;
/// The paper's specification: pointing error, deg.
pub const SPEC_POINTING_DEG: f64 = 0.0667;

/// `report.json`.
#[derive(Debug, Serialize)]
pub struct Report<'a> {
    /// The profile's name.
    pub profile: &'a str,
    /// The run's settings.
    pub parameters: &'a RunSettings,
    /// The summary and metrics.
    #[serde(flatten)]
    pub summary: &'a RunSummary,
}

/// `timing.json`: how long a run took on this machine.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Timing {
    /// Wall-clock time of the run, its set-up included, s.
    pub wall_s: f64,
    /// Simulated track time over wall-clock time.
    pub speed_vs_real_time: f64,
}

impl Timing {
    /// The timing of a run of `duration_s` of track that took `wall`.
    pub fn of(duration_s: f64, wall: std::time::Duration) -> Self {
        let wall_s = wall.as_secs_f64();
        Timing {
            wall_s,
            speed_vs_real_time: duration_s / wall_s,
        }
    }
}

/// The error time series kept for plots: one point per bucket of `every` ticks, the
/// value of largest magnitude in the bucket, so peaks survive the decimation.
#[derive(Debug, Default, Clone)]
pub struct ErrorSeries {
    every: u64,
    seen: u64,
    bucket_t: f64,
    bucket: [f64; CHANNELS],
    /// Track time at the start of each bucket, s.
    pub t_s: Vec<f64>,
    /// True feed error along X, Y, Z, mm.
    pub feed_xyz_mm: [Vec<f64>; 3],
    /// True cabin error along X, Y, Z, mm.
    pub cabin_xyz_mm: [Vec<f64>; 3],
    /// True feed position error, mm.
    pub feed_mm: Vec<f64>,
    /// True cabin position error, mm.
    pub cabin_mm: Vec<f64>,
    /// True feed pointing error, deg.
    pub feed_point_deg: Vec<f64>,
    /// True cabin pitch error, deg.
    pub cabin_point_deg: Vec<f64>,
}

const CHANNELS: usize = 10;

impl ErrorSeries {
    /// Keeps about `points` points of a run of `ticks` ticks.
    pub fn new(ticks: u64, points: u64) -> Self {
        ErrorSeries {
            every: (ticks / points.max(1)).max(1),
            ..ErrorSeries::default()
        }
    }

    /// Offers one tick.
    pub fn push(&mut self, s: &TelemetrySample) {
        let feed = s.feed_true.translation.vector - s.feed_des.translation.vector;
        let cabin = s.cabin_true.translation.vector - s.cabin_des.translation.vector;
        let values = [
            feed.x * 1e3,
            feed.y * 1e3,
            feed.z * 1e3,
            cabin.x * 1e3,
            cabin.y * 1e3,
            cabin.z * 1e3,
            feed.norm() * 1e3,
            cabin.norm() * 1e3,
            axis_angle_between(&s.feed_true, &s.feed_des).to_degrees(),
            axis_angle_between(&s.cabin_true, &s.cabin_des).to_degrees(),
        ];
        if self.seen.is_multiple_of(self.every) {
            self.bucket_t = s.t_s;
            self.bucket = values;
        } else {
            for (kept, v) in self.bucket.iter_mut().zip(values) {
                // NaN never wins, so an unknown value does not hide a known peak.
                if v.abs() > kept.abs() || kept.is_nan() {
                    *kept = v;
                }
            }
        }
        self.seen += 1;
        if self.seen.is_multiple_of(self.every) {
            self.flush();
        }
    }

    fn flush(&mut self) {
        let b = self.bucket;
        self.t_s.push(self.bucket_t);
        for i in 0..3 {
            self.feed_xyz_mm[i].push(b[i]);
            self.cabin_xyz_mm[i].push(b[3 + i]);
        }
        self.feed_mm.push(b[6]);
        self.cabin_mm.push(b[7]);
        self.feed_point_deg.push(b[8]);
        self.cabin_point_deg.push(b[9]);
    }

    /// Closes a partly filled last bucket.
    pub fn finish(&mut self) {
        if !self.seen.is_multiple_of(self.every) {
            self.flush();
        }
    }

    /// (t, v) pairs of one channel.
    pub fn points(&self, v: &[f64]) -> Vec<(f64, f64)> {
        self.t_s.iter().copied().zip(v.iter().copied()).collect()
    }
}

/// The run's plots: (file name, SVG).
pub fn plots(e: &ErrorSeries) -> Vec<(&'static str, String)> {
    let series = |name: &str, k: usize, v: &[f64]| Series {
        name: name.into(),
        color: PALETTE[k],
        points: e.points(v),
    };
    let position = Plot {
        title: "Position error: cabin and feed".into(),
        x_label: "track time [s]".into(),
        y_label: "error [mm]".into(),
        series: vec![
            series("cabin", 1, &e.cabin_mm),
            series("feed", 0, &e.feed_mm),
        ],
        references: vec![Reference {
            label: "spec 4 mm".into(),
            y: SPEC_POSITION_MM,
        }],
    };
    let feed_xyz = Plot {
        title: "Feed position error by axis".into(),
        x_label: "track time [s]".into(),
        y_label: "error [mm]".into(),
        series: vec![
            series("X", 0, &e.feed_xyz_mm[0]),
            series("Y", 1, &e.feed_xyz_mm[1]),
            series("Z", 2, &e.feed_xyz_mm[2]),
            series("total", 5, &e.feed_mm),
        ],
        references: vec![Reference {
            label: "spec 4 mm".into(),
            y: SPEC_POSITION_MM,
        }],
    };
    let pointing = Plot {
        title: "Pointing error: cabin pitch and feed".into(),
        x_label: "track time [s]".into(),
        y_label: "error [deg]".into(),
        series: vec![
            series("cabin", 1, &e.cabin_point_deg),
            series("feed", 0, &e.feed_point_deg),
        ],
        references: vec![Reference {
            label: "spec 0.0667°".into(),
            y: SPEC_POINTING_DEG,
        }],
    };
    vec![
        ("position_error.svg", position.to_svg()),
        ("feed_error_xyz.svg", feed_xyz.to_svg()),
        ("pointing_error.svg", pointing.to_svg()),
    ]
}

/// An output folder whose files appear only on [`OutputDir::commit`].
pub struct OutputDir {
    dir: PathBuf,
    staged: Vec<(PathBuf, PathBuf)>,
}

impl OutputDir {
    /// Creates `dir` if needed and checks that it can be written.
    pub fn create(dir: &Path) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output folder {}", dir.display()))?;
        let probe = dir.join(".feedtrack-write-test");
        std::fs::write(&probe, b"")
            .with_context(|| format!("output folder {} is not writable", dir.display()))?;
        let _ = std::fs::remove_file(&probe);
        Ok(OutputDir {
            dir: dir.to_path_buf(),
            staged: Vec::new(),
        })
    }

    /// The temporary path for `name`; it becomes `dir/name` on commit.
    pub fn stage(&mut self, name: &str) -> PathBuf {
        let tmp = self.dir.join(format!(".{name}.partial"));
        self.staged.push((tmp.clone(), self.dir.join(name)));
        tmp
    }

    /// Writes `contents` as `name`, staged.
    pub fn write(&mut self, name: &str, contents: &[u8]) -> anyhow::Result<()> {
        let tmp = self.stage(name);
        std::fs::write(&tmp, contents).with_context(|| format!("cannot write {}", tmp.display()))
    }

    /// Renames every staged file into place.
    pub fn commit(mut self) -> anyhow::Result<()> {
        for (tmp, target) in std::mem::take(&mut self.staged) {
            std::fs::rename(&tmp, &target)
                .with_context(|| format!("cannot move {} into place", target.display()))?;
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        // Not committed: remove what was staged.
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use feedtrack_control::{Legs, Pose};

    fn sample(t_s: f64, feed_z_m: f64) -> TelemetrySample {
        let p = Pose::identity();
        TelemetrySample {
            t_s,
            utc_unix_s: f64::NAN,
            hour_angle_rad: 0.0,
            ra_app_rad: f64::NAN,
            dec_app_rad: 0.0,
            feed_des: p,
            feed_meas: p,
            feed_true: Pose::translation(0.0, 0.0, feed_z_m),
            cabin_des: p,
            cabin_meas: p,
            cabin_pred: p,
            cabin_true: p,
            leg_cmd: Legs::zeros(),
            leg_act: Legs::zeros(),
            cable_cmd: Legs::zeros(),
            kp: Legs::zeros(),
            ki: Legs::zeros(),
            kd: Legs::zeros(),
            feed_pos_err_m: 0.0,
            feed_point_err_rad: 0.0,
            cabin_pos_err_m: 0.0,
            cabin_point_err_rad: 0.0,
            loop_late_s: 0.0,
        }
    }

    #[test]
    fn decimation_keeps_each_buckets_peak() {
        let mut e = ErrorSeries::new(1000, 10);
        for k in 0..1005 {
            // A single 5 mm spike at tick 437 among 0.1 mm values, and a negative one.
            let z = match k {
                437 => 0.005,
                712 => -0.003,
                _ => 0.0001,
            };
            e.push(&sample(k as f64 * 1e-3, z));
        }
        e.finish();
        assert_eq!(e.t_s.len(), 11, "ten full buckets and the partial last one");
        assert_eq!(e.t_s[4], 0.4);
        assert!((e.feed_xyz_mm[2][4] - 5.0).abs() < 1e-12);
        assert!((e.feed_xyz_mm[2][7] + 3.0).abs() < 1e-12, "sign kept");
        assert!((e.feed_mm[7] - 3.0).abs() < 1e-12);
        assert!((e.feed_xyz_mm[2][0] - 0.1).abs() < 1e-12);
    }
}
