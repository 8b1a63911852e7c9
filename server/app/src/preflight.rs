//! Track preflight: before an observation starts, the whole track is checked against
//! what the machine can do, so a refusal comes before the cabin moves and names the
//! limit and the hour angle where it fails.

use feedtrack_control::Legs;
use feedtrack_control::cable_robot::Wrench;
use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::stewart::Stewart;
use feedtrack_control::trajectory::Track;

/// Smallest cable tension accepted anywhere on a track, N: a slack cable loses control
/// of the cabin, and the margin absorbs wind and the platform's reaction.
pub const MIN_TENSION_N: f64 = 50.0;

/// Track points checked per second of track, and at least this many in all.
const POINTS_PER_SECOND: f64 = 2.0;
const MIN_POINTS: usize = 200;

/// Why a track was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{limit} at hour angle {hour_angle_deg:.3} deg: {detail}")]
pub struct PreflightError {
    /// Which limit: "cable workspace" or "cable speed".
    pub limit: &'static str,
    /// Where on the track, deg.
    pub hour_angle_deg: f64,
    /// The numbers.
    pub detail: String,
}

/// What the preflight found along an accepted track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreflightReport {
    /// Smallest cable tension along the track, N.
    pub min_tension_n: f64,
    /// Largest cable tension along the track, N.
    pub max_tension_n: f64,
    /// Fastest cable length change, m/s.
    pub max_cable_speed_m_s: f64,
}

/// Checks `track` against the cable workspace (positive tensions with margin from the
/// sag-aware statics) and the winch speed. The plan holds the Stewart platform at home
/// all along (the desired cabin is the desired feed less the home offset), so its stroke
/// and speed limits bind only on disturbances, which the tick's shaping checks.
pub fn check(
    track: &Track,
    config: &ControllerConfig,
    max_cable_speed_m_s: f64,
) -> Result<PreflightReport, PreflightError> {
    let stewart = Stewart::new(&config.stewart);
    let n = ((track.duration_s() * POINTS_PER_SECOND) as usize).max(MIN_POINTS);
    let dt = track.duration_s() / n as f64;
    let mut report = PreflightReport {
        min_tension_n: f64::INFINITY,
        max_tension_n: 0.0,
        max_cable_speed_m_s: 0.0,
    };
    let mut previous: Option<Legs> = None;
    let mut warm = None;
    for k in 0..=n {
        let t = k as f64 * dt;
        let h_deg = track.hour_angle_at(t).to_degrees();
        let fail = |limit, detail| PreflightError {
            limit,
            hour_angle_deg: h_deg,
            detail,
        };
        let cabin = track.nominal_cabin_pose_at(t, &stewart.home);
        let statics = config
            .cables
            .sag_compensated(&cabin, &Wrench::zeros(), warm.as_ref())
            .map_err(|e| fail("cable workspace", e.to_string()))?;
        warm = Some(statics);
        for (i, &tension) in statics.tensions_n.iter().enumerate() {
            if tension.is_nan() || tension < MIN_TENSION_N {
                return Err(fail(
                    "cable workspace",
                    format!(
                        "cable {} tension {tension:.0} N is below {MIN_TENSION_N:.0} N",
                        i + 1
                    ),
                ));
            }
        }
        report.min_tension_n = report.min_tension_n.min(statics.tensions_n.min());
        report.max_tension_n = report.max_tension_n.max(statics.tensions_n.max());
        if let Some(prev) = previous {
            let speed = (statics.unstretched_m - prev).amax() / dt;
            report.max_cable_speed_m_s = report.max_cable_speed_m_s.max(speed);
            if speed > max_cable_speed_m_s {
                return Err(fail(
                    "cable speed",
                    format!("{speed:.3} m/s exceeds the winches' {max_cable_speed_m_s:.3} m/s"),
                ));
            }
        }
        previous = Some(statics.unstretched_m);
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use feedtrack_control::frames::Site;
    use feedtrack_control::trajectory::TrackRate;

    #[test]
    fn the_papers_track_passes_with_its_tensions() {
        let config = ControllerConfig::fifty_metre_model();
        let r = check(&Track::paper(), &config, 0.7).unwrap();
        assert!(r.min_tension_n > 300.0 && r.max_tension_n < 700.0, "{r:?}");
    }

    #[test]
    fn a_source_far_from_the_zenith_leaves_the_cable_workspace() {
        let config = ControllerConfig::fifty_metre_model();
        // Declination −30° at latitude 25°: 55° from the zenith at transit, beyond the
        // towers' reach.
        let track = Track::new(
            Site::fast_50m(),
            (-30f64).to_radians(),
            (-5f64).to_radians(),
            5f64.to_radians(),
            TrackRate::FeedSpeed(0.005),
        )
        .unwrap();
        let e = check(&track, &config, 0.7).unwrap_err();
        assert_eq!(e.limit, "cable workspace", "{e}");
    }

    #[test]
    fn a_fast_track_exceeds_the_winch_speed() {
        let config = ControllerConfig::fifty_metre_model();
        let track = Track::new(
            Site::fast_50m(),
            30f64.to_radians(),
            (-8f64).to_radians(),
            8f64.to_radians(),
            TrackRate::FeedSpeed(2.0),
        )
        .unwrap();
        let e = check(&track, &config, 0.7).unwrap_err();
        assert_eq!(e.limit, "cable speed", "{e}");
    }
}
