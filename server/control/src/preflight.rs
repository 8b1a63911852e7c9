//! Track preflight: before an observation starts, the whole track is checked against
//! what the machine can do, so a refusal comes before the cabin moves and names the
//! limit and the hour angle where it fails.
//!
//! At points along the track the planned cabin pose goes through
//! [`crate::workspace::check_cabin_pose`] — the zenith angle, a tension-only
//! balance, the tensions with their margins, cables clear of each other and of the
//! cabin's shell as their sagging curves, the tracker's range, and the Stewart
//! platform's planned pose (home: the plan puts the feed where the cabin's home offset
//! says; its stroke, clearance and joint limits bind on disturbances, which the tick
//! checks on every command) — and the cable speed between points against the winches'.

use crate::Legs;
use crate::controller::ControllerConfig;
use crate::stewart::Stewart;
use crate::trajectory::Track;
use crate::workspace::{Limit, check_cabin_pose};

/// Track points checked per second of track, and at least this many in all.
const POINTS_PER_SECOND: f64 = 2.0;
const MIN_POINTS: usize = 200;

/// Why a track was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{limit} at hour angle {hour_angle_deg:.3} deg: {detail}")]
pub struct PreflightError {
    /// Which limit: a [`Limit`]'s name, or "cable speed".
    pub limit: &'static str,
    /// Where on the track, deg.
    pub hour_angle_deg: f64,
    /// The numbers.
    pub detail: String,
}

/// What the preflight found along an accepted track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreflightReport {
    /// Smallest cable tension at the cabin along the track, N.
    pub min_tension_n: f64,
    /// Largest cable tension at a winch along the track, N.
    pub max_tension_n: f64,
    /// Fastest cable length change, m/s.
    pub max_cable_speed_m_s: f64,
    /// Smallest gap between two cables' surfaces, m.
    pub min_cable_gap_m: f64,
    /// Smallest angle of a cable above the cabin's shell, rad.
    pub min_shell_angle_rad: f64,
    /// Farthest the cabin comes from the tracker, m.
    pub max_tracker_range_m: f64,
}

/// Checks `track` against the workspace limits of `config` and the winch speed
/// `max_cable_speed_m_s`; the first failure, in track order, is the refusal.
pub fn check(
    track: &Track,
    config: &ControllerConfig,
    max_cable_speed_m_s: f64,
) -> Result<PreflightReport, PreflightError> {
    let stewart = Stewart::new(&config.stewart);
    let limits = &config.workspace;
    let n = ((track.duration_s() * POINTS_PER_SECOND) as usize).max(MIN_POINTS);
    let dt = track.duration_s() / n as f64;
    let mut report = PreflightReport {
        min_tension_n: f64::INFINITY,
        max_tension_n: 0.0,
        max_cable_speed_m_s: 0.0,
        min_cable_gap_m: f64::INFINITY,
        min_shell_angle_rad: f64::INFINITY,
        max_tracker_range_m: 0.0,
    };
    let mut previous: Option<Legs> = None;
    let mut warm = None;
    for k in 0..=n {
        let t = k as f64 * dt;
        let hour_angle_deg = track.hour_angle_at(t).to_degrees();
        let cabin = track.nominal_cabin_pose_at(t, &stewart.home);
        let m = check_cabin_pose(
            &config.cables,
            &stewart,
            limits,
            &cabin,
            &stewart.home,
            warm.as_ref(),
        );
        if let Some((limit, failure)) = m.first_failure(limits) {
            return Err(PreflightError {
                limit: limit.name(),
                hour_angle_deg,
                detail: failure.to_string(),
            });
        }
        let statics = m
            .statics
            .expect("a pose that passes every limit has its statics");
        warm = Some(statics);
        report.min_tension_n = report.min_tension_n.min(m.min_tension.1);
        report.max_tension_n = report.max_tension_n.max(m.max_tension.1);
        report.min_cable_gap_m = report.min_cable_gap_m.min(m.cable_gap.1);
        report.min_shell_angle_rad = report.min_shell_angle_rad.min(m.shell_angle.1);
        report.max_tracker_range_m = report.max_tracker_range_m.max(m.tracker_range_m);
        if let Some(prev) = previous {
            let speed = (statics.unstretched_m - prev).amax() / dt;
            report.max_cable_speed_m_s = report.max_cable_speed_m_s.max(speed);
            if speed > max_cable_speed_m_s {
                return Err(PreflightError {
                    limit: "cable speed",
                    hour_angle_deg,
                    detail: format!(
                        "{speed:.3} m/s exceeds the winches' {max_cable_speed_m_s:.3} m/s"
                    ),
                });
            }
        }
        previous = Some(statics.unstretched_m);
    }
    Ok(report)
}

/// The names a refusal's `limit` can take, for documentation and tests.
pub fn limit_names() -> impl Iterator<Item = &'static str> {
    Limit::ALL
        .into_iter()
        .map(Limit::name)
        .chain(std::iter::once("cable speed"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::Site;
    use crate::trajectory::TrackRate;
    use nalgebra::Point3;

    fn track(declination_deg: f64, from_deg: f64, to_deg: f64, speed_m_s: f64) -> Track {
        Track::new(
            Site::fast_50m(),
            declination_deg.to_radians(),
            from_deg.to_radians(),
            to_deg.to_radians(),
            TrackRate::FeedSpeed(speed_m_s),
        )
        .unwrap()
    }

    #[test]
    fn the_papers_track_passes_with_its_margins() {
        let config = ControllerConfig::fifty_metre_model();
        let r = check(&Track::paper(), &config, 0.7).unwrap();
        println!("{r:?}");
        assert!(r.min_tension_n > 300.0 && r.max_tension_n < 800.0, "{r:?}");
        assert!(
            r.min_cable_gap_m > config.workspace.cable_clearance_m,
            "{r:?}"
        );
        assert!(
            r.min_shell_angle_rad > config.workspace.shell_angle_rad,
            "{r:?}"
        );
        assert!(
            r.max_tracker_range_m < config.workspace.tracker_range_m,
            "{r:?}"
        );
    }

    #[test]
    fn a_source_far_from_the_zenith_leaves_the_cable_workspace() {
        let config = ControllerConfig::fifty_metre_model();
        // Declination −30° at latitude 25°: 55° from the zenith at transit.
        let e = check(&track(-30.0, -5.0, 5.0, 0.005), &config, 0.7).unwrap_err();
        assert_eq!(e.limit, "zenith angle", "{e}");
        assert!((e.hour_angle_deg + 5.0).abs() < 1e-9, "{e}");
    }

    #[test]
    fn a_fast_track_exceeds_the_winch_speed() {
        let config = ControllerConfig::fifty_metre_model();
        let e = check(&track(30.0, -8.0, 8.0, 2.0), &config, 0.7).unwrap_err();
        assert_eq!(e.limit, "cable speed", "{e}");
    }

    #[test]
    fn each_workspace_limit_refuses_naming_itself_and_where() {
        let base = ControllerConfig::fifty_metre_model();
        let paper = Track::paper();
        let refused = |config: ControllerConfig| check(&paper, &config, 0.7).unwrap_err();
        let mut c = base;
        c.workspace.max_tension_n = 600.0;
        let e = refused(c);
        assert_eq!(e.limit, "cable tension high", "{e}");
        assert!(e.detail.contains("600 N"), "{e}");
        let mut c = base;
        c.workspace.min_tension_n = 500.0;
        assert_eq!(refused(c).limit, "cable tension low");
        let mut c = base;
        c.workspace.cable_clearance_m = 1.0;
        assert_eq!(refused(c).limit, "cable clearance");
        let mut c = base;
        c.workspace.shell_angle_rad = 10f64.to_radians();
        assert_eq!(refused(c).limit, "cable and cabin shell");
        let mut c = base;
        c.workspace.tracker_range_m = 12.0;
        let e = refused(c);
        assert_eq!(e.limit, "tracker range", "{e}");
        // The cabin is 12.31–12.65 m from the pillar on the paper's track, farthest at
        // its ends: refused at the first point.
        assert!((e.hour_angle_deg + 8.0).abs() < 1e-9, "{e}");
        let mut c = base;
        c.workspace.tracker_station_m = Point3::new(-12.0, 0.0, 5.0);
        let e = refused(c);
        assert_eq!(e.limit, "tracker range", "{e}");
        let mut c = base;
        c.stewart.leg_diameter_m = 0.2;
        let e = refused(c);
        assert_eq!(e.limit, "stewart platform", "{e}");
        assert!(e.detail.contains("legs"), "{e}");
        // Every limit named here is one the module documents.
        let names: Vec<_> = limit_names().collect();
        for limit in [
            "cable tension high",
            "cable and cabin shell",
            "stewart platform",
        ] {
            assert!(names.contains(&limit));
        }
    }

    #[test]
    fn a_track_that_leaves_the_tracker_range_midway_names_the_hour_angle() {
        // The station 3 m west of the axis: the cabin is 12.48 m from it at H = −8°,
        // 12.67 m at the meridian and 13.50 m at +8°, so a 12.6 m range ends inside
        // the track.
        let mut config = ControllerConfig::fifty_metre_model();
        config.workspace.tracker_station_m = Point3::new(0.0, 3.0, 5.0);
        config.workspace.tracker_range_m = 12.6;
        let e = check(&Track::paper(), &config, 0.7).unwrap_err();
        assert_eq!(e.limit, "tracker range", "{e}");
        assert!(e.hour_angle_deg > -8.0 && e.hour_angle_deg < 0.0, "{e}");
    }
}
