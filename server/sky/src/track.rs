//! A source's observation as the control loop's [`Track`]: its apparent place over the
//! observation fitted once into an [`ApparentPath`] (a Chebyshev series of the slowly
//! varying part, the Earth's rotation exact), and the track's time 0 pinned to its UTC
//! start, so that the loop follows the sky as the clock has it, not as the loop is
//! ready.
//!
//! Four observing modes come out of it:
//! - [`source_track`]: follow the source from `start` for a duration (`track`);
//! - [`drift_track`]: hold the feed where the source will be at an instant and let the
//!   sky drift through the beam (`drift`);
//! - [`on_off_track`]: follow the source and a position offset from it in turn
//!   (`on-off`);
//! - [`otf_track`]: map about the source by a raster of rows scanned across it
//!   (`otf`, on-the-fly mapping).
//!
//! UT1 advances with the track's SI seconds, as the true UT1 does. SOFA's UTC → UT1 with
//! a fixed UT1 − UTC instead steps by a second at the midnight after a leap second; a
//! track across such a step is refused, naming it.

use feedtrack_control::frames::Site;
use feedtrack_control::trajectory::{ApparentPath, OnOff, Raster, ScanAxis, Track, TrackError};

use crate::apparent::apparent_place;
use crate::interpolate::era;
use crate::source::{EarthOrientation, IcrsSource, InputError, Observer};
use crate::time::{TimeError, UtcInstant};

/// Why a source's track could not be made.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SourceTrackError {
    /// A time the conversions refuse.
    #[error(transparent)]
    Time(#[from] TimeError),
    /// The track itself is refused (its duration, the horizon).
    #[error(transparent)]
    Track(#[from] TrackError),
    /// The observation spans the midnight after a leap second, where UT1 computed from
    /// UTC steps by a second.
    #[error("the observation spans the UT1 step after a leap second (before {0}); split it there")]
    LeapSecond(&'static str),
    /// The site's longitude, latitude or height is out of range.
    #[error(transparent)]
    Site(#[from] InputError),
}

/// UT1 − TAI at `at`, s, as SOFA's UTC → UT1 takes it.
fn ut1_minus_tai_s(earth: &EarthOrientation, at: UtcInstant) -> Result<f64, TimeError> {
    Ok(earth.ut1_minus_utc_s - at.tai_minus_utc_s()?)
}

/// The apparent place of `source` at `observer` over `span_s` from `start`, as the loop
/// evaluates it per tick: [`crate::time`]'s leap seconds, SOFA's full chain at the
/// series' nodes ([`apparent_place`]).
pub fn apparent_path(
    source: &IcrsSource,
    observer: &Observer,
    earth: &EarthOrientation,
    start: UtcInstant,
    span_s: f64,
) -> Result<ApparentPath, SourceTrackError> {
    if !span_s.is_finite() {
        return Err(TrackError::NonFinite.into());
    }
    let dut_start = ut1_minus_tai_s(earth, start)?;
    if ut1_minus_tai_s(earth, start.plus_s(span_s.max(0.0)))? != dut_start {
        return Err(SourceTrackError::LeapSecond("its end"));
    }
    let era0_rad = era(start.tai_s(), dut_start);
    ApparentPath::fit(span_s, era0_rad, |t_s| {
        let place = apparent_place(source, observer, earth, start.plus_s(t_s))?;
        Ok::<_, SourceTrackError>((place.hour_angle_rad, place.declination_rad))
    })
}

/// The Unix time of `at`, ns.
fn unix_ns(at: UtcInstant) -> Result<i64, TimeError> {
    Ok((at.to_unix_s()? * 1e9).round() as i64)
}

/// `track`: `source` followed from `start` for `duration_s` seen from `site`, track
/// time 0 at `start`.
pub fn source_track(
    site: Site,
    source: &IcrsSource,
    earth: &EarthOrientation,
    start: UtcInstant,
    duration_s: f64,
) -> Result<Track, SourceTrackError> {
    let observer = Observer::of_site(&site)?;
    let path = apparent_path(source, &observer, earth, start, duration_s)?;
    Ok(Track::apparent(site, path, duration_s)?.starting_at_unix_ns(unix_ns(start)?))
}

/// `drift`: the feed held from `start` for `duration_s` where `source` is at `at` (its
/// apparent place then), the sky drifting through the beam.
pub fn drift_track(
    site: Site,
    source: &IcrsSource,
    earth: &EarthOrientation,
    start: UtcInstant,
    duration_s: f64,
    at: UtcInstant,
) -> Result<Track, SourceTrackError> {
    let observer = Observer::of_site(&site)?;
    let place = apparent_place(source, &observer, earth, at)?;
    let era0_rad = era(start.tai_s(), ut1_minus_tai_s(earth, start)?);
    Ok(Track::hold(
        site,
        place.declination_rad,
        place.hour_angle_rad,
        duration_s,
    )?
    .starting_at_unix_ns(unix_ns(start)?)
    .with_era_at_start(era0_rad))
}

/// Position switching as an astronomer gives it: the off position's offset from the
/// source on the sky, arcmin (in right ascension, `offset_ra_arcmin` = Δα·cos δ, positive
/// east; in declination, positive north), the dwell on each and the moves between, s,
/// and the number of cycles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnOffSpec {
    /// Δα·cos δ of the off position, arcmin.
    pub offset_ra_arcmin: f64,
    /// Δδ of the off position, arcmin.
    pub offset_dec_arcmin: f64,
    /// Time on the source per cycle, s.
    pub on_s: f64,
    /// Time on the off position per cycle, s.
    pub off_s: f64,
    /// Time of each move between them, s.
    pub slew_s: f64,
    /// Cycles (on, move, off, move back).
    pub cycles: u32,
}

impl OnOffSpec {
    /// The pattern for a source at declination `declination_rad`: Δα·cos δ becomes an
    /// hour-angle offset of −Δα.
    pub fn pattern(&self, declination_rad: f64) -> Result<OnOff, TrackError> {
        let arcmin = std::f64::consts::PI / (180.0 * 60.0);
        let cos_dec = declination_rad.cos();
        if cos_dec < 1e-6 {
            return Err(TrackError::OnOff(
                "an offset in right ascension at the pole",
            ));
        }
        let pattern = OnOff {
            hour_angle_offset_rad: -self.offset_ra_arcmin * arcmin / cos_dec,
            declination_offset_rad: self.offset_dec_arcmin * arcmin,
            on_s: self.on_s,
            off_s: self.off_s,
            slew_s: self.slew_s,
            cycles: self.cycles,
        };
        pattern.validate()?;
        Ok(pattern)
    }
}

/// `on-off`: `source` seen from `site` from `start`, switched to the off position of
/// `spec` and back `spec.cycles` times; the track lasts the pattern.
pub fn on_off_track(
    site: Site,
    source: &IcrsSource,
    earth: &EarthOrientation,
    start: UtcInstant,
    spec: &OnOffSpec,
) -> Result<Track, SourceTrackError> {
    let observer = Observer::of_site(&site)?;
    let declination_rad = apparent_place(source, &observer, earth, start)?.declination_rad;
    let pattern = spec.pattern(declination_rad)?;
    let track = source_track(site, source, earth, start, pattern.duration_s())?;
    Ok(track.with_on_off(pattern)?)
}

/// An on-the-fly map as an astronomer gives it, on the sky about the source: rows of
/// `row_length_arcmin` along `scan_axis`, `rows` of them `row_spacing_arcmin` apart
/// (the map `row_length_arcmin` × (`rows` − 1)·`row_spacing_arcmin`), each scanned at
/// `scan_speed_arcmin_s`, with `turnaround_s` for the run-up, each turnaround and the
/// run-out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OtfSpec {
    /// The axis the rows run along.
    pub scan_axis: ScanAxis,
    /// Length of each row on the sky, arcmin.
    pub row_length_arcmin: f64,
    /// Rows.
    pub rows: u32,
    /// Distance between neighbouring rows on the sky, arcmin.
    pub row_spacing_arcmin: f64,
    /// Speed along a row on the sky, arcmin/s.
    pub scan_speed_arcmin_s: f64,
    /// Time of the run-up, of each turnaround and of the run-out, s.
    pub turnaround_s: f64,
}

impl OtfSpec {
    /// The map in the control loop's units.
    pub fn raster(&self) -> Result<Raster, TrackError> {
        let arcmin = std::f64::consts::PI / (180.0 * 60.0);
        let raster = Raster {
            scan_axis: self.scan_axis,
            row_length_rad: self.row_length_arcmin * arcmin,
            rows: self.rows,
            row_spacing_rad: self.row_spacing_arcmin * arcmin,
            scan_speed_rad_s: self.scan_speed_arcmin_s * arcmin,
            turnaround_s: self.turnaround_s,
        };
        raster.validate()?;
        Ok(raster)
    }

    /// How long the map takes, s.
    pub fn duration_s(&self) -> Result<f64, TrackError> {
        Ok(self.raster()?.duration_s())
    }
}

/// `otf`: `source` seen from `site` from `start`, mapped by the raster of `spec`; the
/// track lasts the map.
pub fn otf_track(
    site: Site,
    source: &IcrsSource,
    earth: &EarthOrientation,
    start: UtcInstant,
    spec: &OtfSpec,
) -> Result<Track, SourceTrackError> {
    let raster = spec.raster()?;
    let track = source_track(site, source, earth, start, raster.duration_s())?;
    Ok(track.with_raster(raster)?)
}
