//! The observation track: where the source is, as hour angle and declination, at every
//! track time. Three kinds of path:
//!
//! - a fixed declination followed from one hour angle to another, either at the sidereal
//!   rate or at a constant feed speed along the focal surface (the paper's experiment
//!   uses 0.5 cm/s, §6): [`Track::new`];
//! - one place held still for a time, the sky drifting through the beam: [`Track::hold`];
//! - a source's apparent place from the real clock, [`ApparentPath`]: the slowly varying
//!   part (the declination, and the Earth rotation angle minus the hour angle) as a
//!   Chebyshev series fitted once to full evaluations before the run, the Earth's
//!   rotation added exactly at every tick: [`Track::apparent`];
//! - either of the last two alternated with an offset position, on and off the source,
//!   [`OnOff`]: [`Track::with_on_off`];
//! - or mapped about by a raster of rows scanned across it (on-the-fly mapping),
//!   [`Raster`]: [`Track::with_raster`].
//!
//! Every kind is `Copy` and evaluated in constant time without allocating, so the
//! controller holds its track inline on the real-time thread.

use nalgebra::{Unit, Vector3};

use crate::Pose;
use crate::frames::{FrameError, SIDEREAL_RATE_RAD_S, Site, cabin_from_feed, feed_pose};

mod raster;
pub use raster::{RASTER_MAX_OFFSET_RAD, RASTER_MAX_ROWS, Raster, ScanAxis};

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
    /// A duration not positive, or longer than the path it follows (s).
    #[error("duration {0} s is not positive or outside the path's {1} s")]
    Duration(f64, f64),
    /// An on-off pattern that is none.
    #[error("on-off: {0}")]
    OnOff(&'static str),
    /// A raster map that is none.
    #[error("otf: {0}")]
    Raster(&'static str),
}

/// How many Chebyshev coefficients an [`ApparentPath`] keeps per quantity.
pub const APPARENT_PATH_COEFFICIENTS: usize = 24;
/// The longest [`ApparentPath`], s (12 h: longer than any source stays in a workspace).
pub const APPARENT_PATH_MAX_S: f64 = 43_200.0;
/// The Earth rotation angle's rate, rad per second of UT1 (IAU 2000:
/// 2π × 1.00273781191135448 per UT1 day).
pub const EARTH_ROTATION_RATE_RAD_S: f64 =
    std::f64::consts::TAU * 1.002_737_811_911_354_5 / 86_400.0;

/// A Chebyshev series on [0, span_s].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Chebyshev {
    span_s: f64,
    c: [f64; APPARENT_PATH_COEFFICIENTS],
}

impl Chebyshev {
    /// The `k`-th of the `APPARENT_PATH_COEFFICIENTS` nodes (first kind) on [0, span_s].
    fn node(span_s: f64, k: usize) -> f64 {
        let n = APPARENT_PATH_COEFFICIENTS as f64;
        let x = (std::f64::consts::PI * (k as f64 + 0.5) / n).cos();
        0.5 * (x + 1.0) * span_s
    }

    /// The interpolating series through `values` at [`Chebyshev::node`] 0, 1, ….
    fn through(span_s: f64, values: &[f64; APPARENT_PATH_COEFFICIENTS]) -> Self {
        let n = APPARENT_PATH_COEFFICIENTS;
        let mut c = [0.0; APPARENT_PATH_COEFFICIENTS];
        for (j, cj) in c.iter_mut().enumerate() {
            let sum: f64 = values
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    v * (std::f64::consts::PI * j as f64 * (k as f64 + 0.5) / n as f64).cos()
                })
                .sum();
            *cj = 2.0 * sum / n as f64;
        }
        c[0] *= 0.5;
        Chebyshev { span_s, c }
    }

    /// The series at `t_s` (clamped into the span), by Clenshaw's recurrence.
    fn at(&self, t_s: f64) -> f64 {
        let x = (2.0 * t_s.clamp(0.0, self.span_s) / self.span_s - 1.0).clamp(-1.0, 1.0);
        let (mut b1, mut b2) = (0.0, 0.0);
        for &c in self.c.iter().skip(1).rev() {
            let b0 = 2.0 * x * b1 - b2 + c;
            b2 = b1;
            b1 = b0;
        }
        self.c[0] + x * b1 - b2
    }
}

/// Wraps an angle into (−π, π].
fn wrap_pi(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = (angle_rad + PI).rem_euclid(TAU) - PI;
    if a == -PI { PI } else { a }
}

/// A source's apparent hour angle and declination over `span_s` seconds from an epoch:
/// H(t) = ERA₀ + ω·t − d(t), with ω the Earth rotation angle's rate, and d (the Earth
/// rotation angle minus the hour angle: precession, nutation, aberration, the site's
/// longitude) and the declination Chebyshev series fitted to full evaluations at
/// [`APPARENT_PATH_COEFFICIENTS`] nodes. UT1 advances with the track's seconds, as the
/// true UT1 does; a path across a leap second is the caller's to refuse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApparentPath {
    era0_rad: f64,
    era_minus_hour_angle: Chebyshev,
    declination: Chebyshev,
}

impl ApparentPath {
    /// Fits the path over `span_s` (0 < span ≤ [`APPARENT_PATH_MAX_S`]): `place(t_s)` is
    /// the full evaluation at `t_s` after the epoch (hour angle and declination, rad),
    /// called once per node; `era0_rad` the Earth rotation angle at the epoch.
    pub fn fit<E: From<TrackError>>(
        span_s: f64,
        era0_rad: f64,
        mut place: impl FnMut(f64) -> Result<(f64, f64), E>,
    ) -> Result<Self, E> {
        if !(span_s.is_finite() && era0_rad.is_finite()) {
            return Err(TrackError::NonFinite.into());
        }
        if !(span_s > 0.0 && span_s <= APPARENT_PATH_MAX_S) {
            return Err(TrackError::Duration(span_s, APPARENT_PATH_MAX_S).into());
        }
        let mut d = [0.0; APPARENT_PATH_COEFFICIENTS];
        let mut dec = [0.0; APPARENT_PATH_COEFFICIENTS];
        for k in 0..APPARENT_PATH_COEFFICIENTS {
            let t = Chebyshev::node(span_s, k);
            let (h, delta) = place(t)?;
            if !(h.is_finite() && delta.is_finite()) {
                return Err(TrackError::NonFinite.into());
            }
            if delta.abs() > std::f64::consts::FRAC_PI_2 {
                return Err(TrackError::Declination(delta).into());
            }
            let raw = era0_rad + EARTH_ROTATION_RATE_RAD_S * t - h;
            // d moves by arcseconds over the span: unwrap it about the first node.
            d[k] = if k == 0 {
                wrap_pi(raw)
            } else {
                d[0] + wrap_pi(raw - d[0])
            };
            dec[k] = delta;
        }
        Ok(ApparentPath {
            era0_rad,
            era_minus_hour_angle: Chebyshev::through(span_s, &d),
            declination: Chebyshev::through(span_s, &dec),
        })
    }

    /// The span it was fitted over, s.
    pub fn span_s(&self) -> f64 {
        self.declination.span_s
    }

    /// Apparent hour angle at `t_s`, rad, in (−π, π].
    pub fn hour_angle_rad(&self, t_s: f64) -> f64 {
        let t = t_s.clamp(0.0, self.span_s());
        wrap_pi(self.era0_rad + EARTH_ROTATION_RATE_RAD_S * t - self.era_minus_hour_angle.at(t))
    }

    /// Apparent declination at `t_s`, rad.
    pub fn declination_rad(&self, t_s: f64) -> f64 {
        self.declination.at(t_s)
    }

    /// The Earth rotation angle at the path's epoch, rad.
    pub fn era0_rad(&self) -> f64 {
        self.era0_rad
    }
}

/// Position switching: the source's own place (on) and a place offset from it (off),
/// each dwelt on in turn, `cycles` times, each move between them a half-cosine in time
/// of `slew_s` so that the feed starts and stops at rest. A cycle is on, slew, off,
/// slew back; the pattern ends on the source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnOff {
    /// The off position's hour angle minus the source's, rad.
    pub hour_angle_offset_rad: f64,
    /// The off position's declination minus the source's, rad.
    pub declination_offset_rad: f64,
    /// Time on the source per cycle, s.
    pub on_s: f64,
    /// Time on the off position per cycle, s.
    pub off_s: f64,
    /// Time of each move between them, s.
    pub slew_s: f64,
    /// Cycles.
    pub cycles: u32,
}

/// The most cycles an [`OnOff`] pattern takes.
pub const ON_OFF_MAX_CYCLES: u32 = 10_000;
/// The largest offset of an [`OnOff`] pattern, rad (5°: a position switch, not a slew
/// to another source).
pub const ON_OFF_MAX_OFFSET_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

impl OnOff {
    /// One cycle, s.
    pub fn cycle_s(&self) -> f64 {
        self.on_s + self.off_s + 2.0 * self.slew_s
    }

    /// The whole pattern, s.
    pub fn duration_s(&self) -> f64 {
        f64::from(self.cycles) * self.cycle_s()
    }

    /// Whether it describes a pattern: finite positive times, at least one cycle and at
    /// most [`ON_OFF_MAX_CYCLES`], an offset neither zero nor beyond
    /// [`ON_OFF_MAX_OFFSET_RAD`] in either coordinate.
    pub fn validate(&self) -> Result<(), TrackError> {
        let times = [self.on_s, self.off_s, self.slew_s];
        let offsets = [self.hour_angle_offset_rad, self.declination_offset_rad];
        if !times.iter().chain(&offsets).all(|v| v.is_finite()) {
            return Err(TrackError::NonFinite);
        }
        if times.iter().any(|t| *t <= 0.0) {
            return Err(TrackError::OnOff("on_s, off_s and slew_s must be positive"));
        }
        if self.cycles == 0 || self.cycles > ON_OFF_MAX_CYCLES {
            return Err(TrackError::OnOff("cycles must lie within 1–10000"));
        }
        if offsets.iter().all(|o| *o == 0.0) {
            return Err(TrackError::OnOff(
                "the off position must differ from the source",
            ));
        }
        if offsets.iter().any(|o| o.abs() > ON_OFF_MAX_OFFSET_RAD) {
            return Err(TrackError::OnOff("an offset is larger than 5°"));
        }
        Ok(())
    }

    /// How much of the offset applies at `t_s` (0 on the source, 1 on the off position,
    /// a half-cosine between), constant time.
    pub fn weight(&self, t_s: f64) -> f64 {
        let t = t_s.clamp(0.0, self.duration_s());
        let in_cycle = t - (t / self.cycle_s()).floor() * self.cycle_s();
        let half_cosine = |s: f64| 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
        if in_cycle < self.on_s {
            0.0
        } else if in_cycle < self.on_s + self.slew_s {
            half_cosine((in_cycle - self.on_s) / self.slew_s)
        } else if in_cycle < self.on_s + self.slew_s + self.off_s {
            1.0
        } else {
            1.0 - half_cosine((in_cycle - self.on_s - self.slew_s - self.off_s) / self.slew_s)
        }
    }
}

/// What the feed points at about the source: position switching or a map.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pattern {
    OnOff(OnOff),
    Raster(Raster),
}

/// Where the source is along a track.
#[derive(Debug, Clone, Copy, PartialEq)]
// Inline on purpose: the controller holds its track on the real-time thread, where no
// box may be freed.
#[allow(clippy::large_enum_variant)]
enum Path {
    /// A fixed declination, the hour angle at a constant rate (0: held).
    HourAngle {
        declination_rad: f64,
        hour_angle_start_rad: f64,
        /// Signed rate of the hour angle, rad/s.
        hour_angle_rate: f64,
    },
    /// A source's apparent place from the clock.
    Apparent(ApparentPath),
}

/// A track: where the source is from track time 0 to its duration, and, for a track on
/// the real clock, the UTC instant its time 0 stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    site: Site,
    path: Path,
    duration_s: f64,
    /// Unix time of track time 0, ns (UTC, as the system clock counts it).
    start_unix_ns: Option<i64>,
    /// The Earth rotation angle at track time 0, rad, for a track on the real clock
    /// (a source's path carries its own; a held feed is given it).
    era0_rad: Option<f64>,
    /// Position switching or a map about the source, if any.
    pattern: Option<Pattern>,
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
            path: Path::HourAngle {
                declination_rad,
                hour_angle_start_rad,
                hour_angle_rate: rate_abs * span.signum(),
            },
            duration_s: span.abs() / rate_abs,
            start_unix_ns: None,
            era0_rad: None,
            pattern: None,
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

    /// The feed held where a source of declination `declination_rad` is at hour angle
    /// `hour_angle_rad`, for `duration_s`: a drift scan, the sky moving through the beam.
    pub fn hold(
        site: Site,
        declination_rad: f64,
        hour_angle_rad: f64,
        duration_s: f64,
    ) -> Result<Self, TrackError> {
        if ![declination_rad, hour_angle_rad, duration_s]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(TrackError::NonFinite);
        }
        if declination_rad.abs() > std::f64::consts::FRAC_PI_2 {
            return Err(TrackError::Declination(declination_rad));
        }
        if hour_angle_rad.abs() > std::f64::consts::PI {
            return Err(TrackError::HourAngle(hour_angle_rad));
        }
        if !(duration_s > 0.0 && duration_s <= APPARENT_PATH_MAX_S) {
            return Err(TrackError::Duration(duration_s, APPARENT_PATH_MAX_S));
        }
        if site.source_direction(declination_rad, hour_angle_rad).z <= 0.0 {
            return Err(TrackError::BelowHorizon(hour_angle_rad));
        }
        Ok(Track {
            site,
            path: Path::HourAngle {
                declination_rad,
                hour_angle_start_rad: hour_angle_rad,
                hour_angle_rate: 0.0,
            },
            duration_s,
            start_unix_ns: None,
            era0_rad: None,
            pattern: None,
        })
    }

    /// A source followed along its apparent place `path` for `duration_s` (at most the
    /// path's span). Its altitude is checked every 10 s and at the end.
    pub fn apparent(site: Site, path: ApparentPath, duration_s: f64) -> Result<Self, TrackError> {
        if !duration_s.is_finite() {
            return Err(TrackError::NonFinite);
        }
        if !(duration_s > 0.0 && duration_s <= path.span_s()) {
            return Err(TrackError::Duration(duration_s, path.span_s()));
        }
        let track = Track {
            site,
            path: Path::Apparent(path),
            duration_s,
            start_unix_ns: None,
            era0_rad: None,
            pattern: None,
        };
        let steps = (duration_s / 10.0).ceil() as usize;
        for k in 0..=steps {
            let t = (k as f64 * 10.0).min(duration_s);
            if track.source_direction_at(t).z <= 0.0 {
                return Err(TrackError::BelowHorizon(track.hour_angle_at(t)));
            }
        }
        Ok(track)
    }

    /// The same track with the Earth rotation angle `era0_rad` at its time 0, so that a
    /// held feed's right ascension is known ([`Track::pointed_place_at`]).
    pub fn with_era_at_start(mut self, era0_rad: f64) -> Self {
        self.era0_rad = Some(era0_rad);
        self
    }

    /// The same track with its time 0 at Unix time `start_unix_ns` (UTC): the loop
    /// starts its clock then, not when it is ready.
    pub fn starting_at_unix_ns(mut self, start_unix_ns: i64) -> Self {
        self.start_unix_ns = Some(start_unix_ns);
        self
    }

    /// The same track switched between the source and an offset position by `pattern`,
    /// which must last as long as the track (to the nanosecond).
    pub fn with_on_off(mut self, pattern: OnOff) -> Result<Self, TrackError> {
        pattern.validate()?;
        self.check_pattern_duration(pattern.duration_s())?;
        self.pattern = Some(Pattern::OnOff(pattern));
        Ok(self)
    }

    /// The same track mapped about by `raster`, which must last as long as the track (to
    /// the nanosecond) and keep 1° from the pole.
    pub fn with_raster(mut self, raster: Raster) -> Result<Self, TrackError> {
        raster.validate()?;
        self.check_pattern_duration(raster.duration_s())?;
        let reach_dec_rad = match raster.scan_axis {
            ScanAxis::RightAscension => 0.5 * f64::from(raster.rows - 1) * raster.row_spacing_rad,
            ScanAxis::Declination => 0.5 * raster.row_length_rad + raster.overshoot_rad(),
        };
        let worst_rad = (0..=10)
            .map(|k| {
                self.source_place_at(k as f64 * 0.1 * self.duration_s)
                    .1
                    .abs()
            })
            .fold(0.0, f64::max);
        if worst_rad + reach_dec_rad > 89f64.to_radians() {
            return Err(TrackError::Raster("the map comes within 1° of the pole"));
        }
        self.pattern = Some(Pattern::Raster(raster));
        Ok(self)
    }

    fn check_pattern_duration(&self, pattern_s: f64) -> Result<(), TrackError> {
        if (pattern_s - self.duration_s).abs() > 1e-9 {
            return Err(TrackError::Duration(pattern_s, self.duration_s));
        }
        Ok(())
    }

    /// The position switching of the track, if any.
    pub fn on_off(&self) -> Option<&OnOff> {
        match &self.pattern {
            Some(Pattern::OnOff(p)) => Some(p),
            _ => None,
        }
    }

    /// The raster map of the track, if any.
    pub fn raster(&self) -> Option<&Raster> {
        match &self.pattern {
            Some(Pattern::Raster(r)) => Some(r),
            _ => None,
        }
    }

    /// The source's own hour angle and declination at `t_s`, rad, without any offset.
    pub fn source_place_at(&self, t_s: f64) -> (f64, f64) {
        let t = t_s.clamp(0.0, self.duration_s);
        match self.path {
            Path::HourAngle {
                declination_rad,
                hour_angle_start_rad,
                hour_angle_rate,
            } => (hour_angle_start_rad + hour_angle_rate * t, declination_rad),
            Path::Apparent(p) => (p.hour_angle_rad(t), p.declination_rad(t)),
        }
    }

    /// The hour angle and declination pointed at, at `t_s`, rad: the source's place,
    /// and on top of it the offset of position switching or of the map, if any.
    fn pointed_at(&self, t_s: f64) -> (f64, f64) {
        let (h, d) = self.source_place_at(t_s);
        match &self.pattern {
            None => (h, d),
            Some(Pattern::OnOff(p)) => {
                let w = p.weight(t_s);
                (
                    h + w * p.hour_angle_offset_rad,
                    d + w * p.declination_offset_rad,
                )
            }
            Some(Pattern::Raster(r)) => {
                // East is a smaller hour angle; Δα·cos δ at the declination pointed at.
                let (x, y) = r.offsets_rad(t_s);
                let pointed_dec = d + y;
                (h - x / pointed_dec.cos(), pointed_dec)
            }
        }
    }

    /// Unix time of track time 0, ns, for a track on the real clock.
    pub fn start_unix_ns(&self) -> Option<i64> {
        self.start_unix_ns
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

    /// Declination σ of the source at the start, rad (the same all along but for an
    /// apparent place, which moves by arcseconds).
    pub fn declination_rad(&self) -> f64 {
        self.declination_at(0.0)
    }

    /// Declination pointed at, at time `t_s` after the start, rad: the source's, or an
    /// off position's.
    pub fn declination_at(&self, t_s: f64) -> f64 {
        self.pointed_at(t_s).1
    }

    /// Hour angle at the start, rad.
    pub fn hour_angle_start_rad(&self) -> f64 {
        self.hour_angle_at(0.0)
    }

    /// Hour angle at the end, rad.
    pub fn hour_angle_end_rad(&self) -> f64 {
        self.hour_angle_at(self.duration_s)
    }

    /// Duration of the track, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Length of the feed's path along the focal sphere, m (for an apparent place, that
    /// of its start's declination between its end hour angles).
    pub fn path_length_m(&self) -> f64 {
        let swept_rad = match self.path {
            Path::HourAngle {
                hour_angle_rate, ..
            } => hour_angle_rate.abs() * self.duration_s,
            Path::Apparent(_) => {
                wrap_pi(self.hour_angle_end_rad() - self.hour_angle_start_rad()).abs()
            }
        };
        self.site.focal_radius_m() * self.declination_rad().cos() * swept_rad
    }

    /// Hour angle pointed at, at time `t_s` after the start, rad (the source's, or an
    /// off position's); held at the ends outside [0, duration].
    pub fn hour_angle_at(&self, t_s: f64) -> f64 {
        self.pointed_at(t_s).0
    }

    /// The place pointed at, at `t_s`, rad, from one evaluation of the path: the hour
    /// angle ([`Track::hour_angle_at`]), and the apparent right ascension and
    /// declination — the right ascension CIO-based (the Earth rotation angle plus the
    /// site's east longitude, less the hour angle: the IAU 2006 intermediate right
    /// ascension, which differs from the equinox-based one by the equation of the
    /// origins), in [0, 2π); NaN on a track without a clock (given by hour angle).
    pub fn pointed_place_at(&self, t_s: f64) -> (f64, f64, f64) {
        let (h, d) = self.pointed_at(t_s);
        let era0 = match &self.path {
            Path::Apparent(p) => Some(p.era0_rad()),
            Path::HourAngle { .. } => self.era0_rad,
        };
        let ra = era0.map_or(f64::NAN, |era0| {
            let t = t_s.clamp(0.0, self.duration_s);
            (era0 + EARTH_ROTATION_RATE_RAD_S * t + self.site.longitude_rad - h)
                .rem_euclid(std::f64::consts::TAU)
        });
        (h, ra, d)
    }

    /// The UTC instant of track time `t_s`, Unix s; NaN for a track without a clock.
    pub fn utc_unix_s_at(&self, t_s: f64) -> f64 {
        self.start_unix_ns
            .map_or(f64::NAN, |ns| ns as f64 * 1e-9 + t_s)
    }

    /// Unit vector to the source at time `t_s`, global frame.
    pub fn source_direction_at(&self, t_s: f64) -> Unit<Vector3<f64>> {
        // One evaluation of the path for both angles.
        let (hour_angle_rad, declination_rad) = self.pointed_at(t_s);
        self.site.source_direction(declination_rad, hour_angle_rad)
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
    fn a_held_track_keeps_the_feed_still_while_its_time_runs() {
        let t = Track::hold(Site::fast_50m(), 0.5, 0.05, 120.0).unwrap();
        let first = t.nominal_feed_pose_at(0.0);
        for k in 1..=12 {
            let p = t.nominal_feed_pose_at(k as f64 * 10.0);
            assert_eq!(p, first, "at {} s", k * 10);
        }
        assert_eq!(t.duration_s(), 120.0);
        assert_eq!(t.path_length_m(), 0.0);
        assert_eq!(
            Track::hold(Site::fast_50m(), 0.5, 0.05, 0.0),
            Err(TrackError::Duration(0.0, APPARENT_PATH_MAX_S))
        );
        assert_eq!(
            Track::hold(Site::fast_50m(), -1.2, 0.0, 10.0),
            Err(TrackError::BelowHorizon(0.0))
        );
    }

    /// An apparent path fitted to a place that moves as a star's does without
    /// precession or aberration (d constant, declination constant) gives the sidereal
    /// rate; and one fitted to a wobbling d and declination reproduces them between
    /// the nodes (the series is exact to rounding on smooth functions of this size).
    #[test]
    fn an_apparent_path_reproduces_what_it_was_fitted_to_between_its_nodes() {
        use std::f64::consts::TAU;
        let span = 7200.0;
        let era0 = 1.0;
        let d = |t: f64| 0.7 + 2e-6 * (TAU * t / 86_400.0).sin() + 1e-9 * t;
        let dec = |t: f64| 0.4 + 1e-6 * (TAU * t / 86_400.0).cos();
        let h = |t: f64| wrap_pi(era0 + EARTH_ROTATION_RATE_RAD_S * t - d(t));
        let path = ApparentPath::fit(span, era0, |t| Ok::<_, TrackError>((h(t), dec(t)))).unwrap();
        let arcsec = (1.0f64 / 3600.0).to_radians();
        for k in 0..=1000 {
            let t = span * k as f64 / 1000.0;
            assert!(
                wrap_pi(path.hour_angle_rad(t) - h(t)).abs() < 1e-6 * arcsec,
                "H at {t}"
            );
            assert!(
                (path.declination_rad(t) - dec(t)).abs() < 1e-6 * arcsec,
                "δ at {t}"
            );
        }
        let track = Track::apparent(Site::fast_50m(), path, 3600.0).unwrap();
        let deg_per_hour =
            (track.hour_angle_at(600.0) - track.hour_angle_at(0.0)).to_degrees() * 6.0;
        assert!((deg_per_hour - 15.041_07).abs() < 1e-3, "{deg_per_hour}");
        assert_eq!(track.hour_angle_at(5000.0), track.hour_angle_end_rad());
        assert_eq!(
            Track::apparent(Site::fast_50m(), path, 7300.0),
            Err(TrackError::Duration(7300.0, span))
        );
        assert_eq!(
            ApparentPath::fit(0.0, era0, |t| Ok::<_, TrackError>((h(t), dec(t)))),
            Err(TrackError::Duration(0.0, APPARENT_PATH_MAX_S))
        );
    }

    /// The pattern's dwell times and its offset: on the source for `on_s`, on the off
    /// position for `off_s`, the moves between starting and ending at rest.
    #[test]
    fn an_on_off_pattern_dwells_on_and_off_for_its_times() {
        let pattern = OnOff {
            hour_angle_offset_rad: -0.003,
            declination_offset_rad: 0.001,
            on_s: 30.0,
            off_s: 20.0,
            slew_s: 5.0,
            cycles: 3,
        };
        assert_eq!(pattern.cycle_s(), 60.0);
        let base = Track::hold(Site::fast_50m(), 0.5, 0.05, 180.0).unwrap();
        let t = base.with_on_off(pattern).unwrap();
        let on = base.source_direction_at(0.0);
        for k in 0..1800 {
            let time = k as f64 * 0.1;
            let in_cycle = time % 60.0;
            let (h, d) = (t.hour_angle_at(time), t.declination_at(time));
            if in_cycle < 30.0 {
                assert_eq!((h, d), (0.05, 0.5), "on at {time}");
                assert_eq!(t.source_direction_at(time), on);
            } else if (35.0..55.0).contains(&in_cycle) {
                assert!(
                    (h - 0.047).abs() < 1e-15 && (d - 0.501).abs() < 1e-15,
                    "off at {time}"
                );
            } else {
                let w = pattern.weight(time);
                assert!((0.0..=1.0).contains(&w), "{w} at {time}");
            }
        }
        // At rest at both ends of a move: the weight's slope is zero there.
        let slope = |t: f64| (pattern.weight(t + 1e-4) - pattern.weight(t - 1e-4)) / 2e-4;
        assert!(slope(30.0 + 1e-3).abs() < 1e-2 && slope(35.0 - 1e-3).abs() < 1e-2);
        assert!(
            (slope(32.5) - std::f64::consts::PI / 10.0).abs() < 1e-6,
            "{}",
            slope(32.5)
        );
        assert_eq!(t.source_place_at(40.0), (0.05, 0.5));
        for bad in [
            OnOff {
                cycles: 0,
                ..pattern
            },
            OnOff {
                slew_s: 0.0,
                ..pattern
            },
            OnOff {
                hour_angle_offset_rad: 0.0,
                declination_offset_rad: 0.0,
                ..pattern
            },
            OnOff {
                declination_offset_rad: 0.1,
                ..pattern
            },
            OnOff {
                on_s: f64::NAN,
                ..pattern
            },
        ] {
            assert!(base.with_on_off(bad).is_err(), "{bad:?}");
        }
        assert_eq!(
            base.with_on_off(OnOff {
                cycles: 2,
                ..pattern
            }),
            Err(TrackError::Duration(120.0, 180.0))
        );
    }

    /// A map lasts its track, keeps off the pole, and points at the source wherever its
    /// offsets are zero.
    #[test]
    fn a_raster_lasts_its_track_and_keeps_off_the_pole() {
        let raster = Raster {
            scan_axis: ScanAxis::Declination,
            row_length_rad: 0.01,
            rows: 3,
            row_spacing_rad: 0.004,
            scan_speed_rad_s: 0.001,
            turnaround_s: 2.0,
        };
        assert_eq!(raster.duration_s(), 38.0);
        let base = Track::hold(Site::fast_50m(), 0.5, 0.05, 38.0).unwrap();
        let mapped = base.with_raster(raster).unwrap();
        assert_eq!(mapped.raster(), Some(&raster));
        assert_eq!(mapped.on_off(), None);
        // The middle row (across 0) at its middle (along 0) is the source.
        let middle_s = 2.0 + 12.0 + 5.0;
        assert!((mapped.declination_at(middle_s) - 0.5).abs() < 1e-15);
        assert!((mapped.hour_angle_at(middle_s) - 0.05).abs() < 1e-15);
        assert_eq!(
            Track::hold(Site::fast_50m(), 0.5, 0.05, 40.0)
                .unwrap()
                .with_raster(raster),
            Err(TrackError::Duration(38.0, 40.0))
        );
        // At 89.7°, a map reaching 0.3° north comes within 1° of the pole.
        let near_pole = Track::hold(Site::fast_50m(), 89.7f64.to_radians(), 0.05, 38.0).unwrap();
        assert_eq!(
            near_pole.with_raster(raster),
            Err(TrackError::Raster("the map comes within 1° of the pole"))
        );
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
