//! The observation track: a source followed from one hour angle to another, either at
//! the sidereal rate or at a constant feed speed along the focal surface (the paper's
//! experiment uses 0.5 cm/s, §6).

use nalgebra::{Unit, Vector3};

use crate::Pose;
use crate::frames::{FrameError, SIDEREAL_RATE_RAD_S, Site, cabin_from_feed, feed_pose};

/// How fast the hour angle advances along a track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackRate {
    /// The Earth's rotation: the hour angle grows at [`SIDEREAL_RATE_RAD_S`]. Only
    /// possible from an earlier to a later hour angle.
    Sidereal,
    /// A constant speed of the feed along the focal sphere, m/s (> 0), in either
    /// direction of the hour angle.
    FeedSpeed(f64),
}

/// Why a track was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// An input was NaN or infinite.
    #[error("non-finite track parameter")]
    NonFinite,
    /// Declination outside [−90°, 90°].
    #[error("declination {:.4}° is outside −90°…90°", .0.to_degrees())]
    Declination(f64),
    /// Hour angle outside [−180°, 180°].
    #[error("hour angle {:.4}° is outside −180°…180°", .0.to_degrees())]
    HourAngle(f64),
    /// Start and end coincide, or the declination is a pole, so the feed cannot move.
    #[error("the track has zero length")]
    Empty,
    /// The feed speed is not positive.
    #[error("feed speed {} mm/s is not positive", .0 * 1e3)]
    FeedSpeed(f64),
    /// The sidereal rate only moves the hour angle forwards.
    #[error("a sidereal track must run from an earlier to a later hour angle")]
    SiderealBackwards,
    /// The source is below the horizon at the given hour angle (rad).
    #[error("the source is below the horizon at hour angle {:.4}°", .0.to_degrees())]
    BelowHorizon(f64),
}

/// A track: a source of fixed declination followed from `hour_angle_start_rad` to
/// `hour_angle_end_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    site: Site,
    declination_rad: f64,
    hour_angle_start_rad: f64,
    hour_angle_end_rad: f64,
    /// Signed rate of the hour angle, rad/s.
    hour_angle_rate: f64,
    duration_s: f64,
}

impl Track {
    /// Builds and validates a track. The source must stay above the horizon for the
    /// whole of it; reachability by the cables and the platform is checked elsewhere.
    pub fn new(
        site: Site,
        declination_rad: f64,
        hour_angle_start_rad: f64,
        hour_angle_end_rad: f64,
        rate: TrackRate,
    ) -> Result<Self, TrackError> {
        let speed = match rate {
            TrackRate::FeedSpeed(v) => v,
            TrackRate::Sidereal => 1.0,
        };
        if ![
            declination_rad,
            hour_angle_start_rad,
            hour_angle_end_rad,
            speed,
        ]
        .iter()
        .all(|v| v.is_finite())
        {
            return Err(TrackError::NonFinite);
        }
        if declination_rad.abs() > std::f64::consts::FRAC_PI_2 {
            return Err(TrackError::Declination(declination_rad));
        }
        for h in [hour_angle_start_rad, hour_angle_end_rad] {
            if h.abs() > std::f64::consts::PI {
                return Err(TrackError::HourAngle(h));
            }
        }
        let span = hour_angle_end_rad - hour_angle_start_rad;
        // The feed moves along a small circle of radius R_f·cos(σ) about the polar
        // axis, so its speed is R_f·cos(σ)·|dH/dt|.
        let arc_per_rad = site.focal_radius_m() * declination_rad.cos();
        if span == 0.0 || arc_per_rad < 1e-9 {
            return Err(TrackError::Empty);
        }
        let rate_abs = match rate {
            TrackRate::Sidereal => {
                if span < 0.0 {
                    return Err(TrackError::SiderealBackwards);
                }
                SIDEREAL_RATE_RAD_S
            }
            TrackRate::FeedSpeed(v) => {
                if v <= 0.0 {
                    return Err(TrackError::FeedSpeed(v));
                }
                v / arc_per_rad
            }
        };
        let track = Track {
            site,
            declination_rad,
            hour_angle_start_rad,
            hour_angle_end_rad,
            hour_angle_rate: rate_abs * span.signum(),
            duration_s: span.abs() / rate_abs,
        };
        // Altitude is monotonic in |H| for a fixed declination, so the lowest point of
        // the track is one of its ends.
        for h in [hour_angle_start_rad, hour_angle_end_rad] {
            if site.source_direction(declination_rad, h).z <= 0.0 {
                return Err(TrackError::BelowHorizon(h));
            }
        }
        Ok(track)
    }

    /// The paper's experiment (§6): σ = 30°, H from −8° to +8°, feed speed 5 mm/s,
    /// on the field model's site.
    pub fn paper() -> Self {
        Track::new(
            Site::fast_50m(),
            30f64.to_radians(),
            (-8f64).to_radians(),
            8f64.to_radians(),
            TrackRate::FeedSpeed(0.005),
        )
        .expect("the paper's track is valid")
    }

    /// The site the track is observed from.
    pub fn site(&self) -> &Site {
        &self.site
    }

    /// Declination σ of the source, rad.
    pub fn declination_rad(&self) -> f64 {
        self.declination_rad
    }

    /// Hour angle at the start, rad.
    pub fn hour_angle_start_rad(&self) -> f64 {
        self.hour_angle_start_rad
    }

    /// Hour angle at the end, rad.
    pub fn hour_angle_end_rad(&self) -> f64 {
        self.hour_angle_end_rad
    }

    /// Duration of the track, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Length of the feed's path along the focal sphere, m.
    pub fn path_length_m(&self) -> f64 {
        self.site.focal_radius_m()
            * self.declination_rad.cos()
            * (self.hour_angle_end_rad - self.hour_angle_start_rad).abs()
    }

    /// Hour angle at time `t_s` after the start, rad; held at the ends outside
    /// [0, duration].
    pub fn hour_angle_at(&self, t_s: f64) -> f64 {
        let t = t_s.clamp(0.0, self.duration_s);
        self.hour_angle_start_rad + self.hour_angle_rate * t
    }

    /// Unit vector to the source at time `t_s`, global frame.
    pub fn source_direction_at(&self, t_s: f64) -> Unit<Vector3<f64>> {
        self.site
            .source_direction(self.declination_rad, self.hour_angle_at(t_s))
    }

    /// Desired feed pose at time `t_s`, its roll taken from `roll_reference` (Eq. 2):
    /// in the loop, the predicted cabin's y-axis; for planning, the nominal one of
    /// [`Track::nominal_feed_pose_at`].
    pub fn feed_pose_at(
        &self,
        t_s: f64,
        roll_reference: &Vector3<f64>,
    ) -> Result<Pose, FrameError> {
        feed_pose(&self.site, &self.source_direction_at(t_s), roll_reference)
    }

    /// The planned feed pose at `t_s`, with the global Y axis (west) as roll reference,
    /// i.e. the cabin's nominal y-axis. The source never reaches the horizon due west
    /// on a valid track, so this cannot degenerate.
    pub fn nominal_feed_pose_at(&self, t_s: f64) -> Pose {
        self.feed_pose_at(t_s, &Vector3::y())
            .expect("a source above the horizon is never parallel to the horizontal Y axis")
    }

    /// The planned cabin pose at `t_s` for the Stewart platform's `home` pose (feed
    /// platform in the cabin frame).
    pub fn nominal_cabin_pose_at(&self, t_s: f64, home: &Pose) -> Pose {
        cabin_from_feed(&self.nominal_feed_pose_at(t_s), home)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_track_is_4_56_m_and_911_s() {
        let t = Track::paper();
        assert!(
            (t.path_length_m() - 4.5566).abs() < 1e-3,
            "{}",
            t.path_length_m()
        );
        assert!((t.duration_s() - 911.3).abs() < 0.2, "{}", t.duration_s());
    }

    #[test]
    fn feed_speed_along_the_focal_sphere_is_the_requested_one() {
        let t = Track::paper();
        let dt = 0.5;
        for k in 0..20 {
            let t0 = k as f64 * 45.0;
            let a = t.nominal_feed_pose_at(t0).translation.vector;
            let b = t.nominal_feed_pose_at(t0 + dt).translation.vector;
            let speed = (b - a).norm() / dt;
            assert!((speed - 0.005).abs() < 1e-8, "speed {speed} at {t0}");
        }
    }

    #[test]
    fn hour_angle_runs_from_start_to_end_and_holds() {
        let t = Track::paper();
        assert_eq!(t.hour_angle_at(-5.0), t.hour_angle_start_rad());
        assert!((t.hour_angle_at(t.duration_s()) - t.hour_angle_end_rad()).abs() < 1e-15);
        assert!((t.hour_angle_at(t.duration_s() / 2.0)).abs() < 1e-12);
        assert_eq!(t.hour_angle_at(1e9), t.hour_angle_end_rad());
    }

    #[test]
    fn sidereal_rate_is_15_degrees_per_sidereal_hour() {
        let t = Track::new(Site::fast_50m(), 0.5, -0.1, 0.1, TrackRate::Sidereal).unwrap();
        let deg_per_hour = (t.hour_angle_at(600.0) - t.hour_angle_at(0.0)).to_degrees() * 6.0;
        assert!((deg_per_hour - 15.041_07).abs() < 1e-4, "{deg_per_hour}");
    }

    #[test]
    fn backwards_track_at_feed_speed_runs_backwards() {
        let t = Track::new(Site::fast_50m(), 0.5, 0.1, -0.1, TrackRate::FeedSpeed(0.01)).unwrap();
        assert!(t.hour_angle_at(1.0) < 0.1);
    }

    #[test]
    fn bad_tracks_are_refused_with_their_reason() {
        let s = Site::fast_50m();
        let fs = TrackRate::FeedSpeed(0.005);
        assert_eq!(
            Track::new(s, f64::NAN, 0.0, 0.1, fs),
            Err(TrackError::NonFinite)
        );
        assert_eq!(
            Track::new(s, 2.0, 0.0, 0.1, fs),
            Err(TrackError::Declination(2.0))
        );
        assert_eq!(
            Track::new(s, 0.5, 0.0, 3.5, fs),
            Err(TrackError::HourAngle(3.5))
        );
        assert_eq!(Track::new(s, 0.5, 0.1, 0.1, fs), Err(TrackError::Empty));
        assert_eq!(
            Track::new(s, 0.5, 0.0, 0.1, TrackRate::FeedSpeed(-1.0)),
            Err(TrackError::FeedSpeed(-1.0))
        );
        assert_eq!(
            Track::new(s, 0.5, 0.1, 0.0, TrackRate::Sidereal),
            Err(TrackError::SiderealBackwards)
        );
        assert_eq!(
            Track::new(s, -1.2, 0.0, 0.1, fs),
            Err(TrackError::BelowHorizon(0.0))
        );
    }
}
