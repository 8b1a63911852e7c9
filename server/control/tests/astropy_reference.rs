//! The source direction checked against an independent astronomy reference: astropy's
//! `HADec` → `AltAz` transformation for an observer at latitude 25°, tabulated in
//! `data/hadec_altaz_astropy.csv` by `tools/astro_reference.py` (Python is needed only
//! to regenerate the table, not to run this test).
//!
//! Tolerance. The table is a pure rotation between the two observed frames to within
//! 2e-11° (the script measures astropy's full path through ICRS against its direct
//! rotation matrices and refuses more than 1e-10°); its values are printed with
//! Python's round-tripping `repr`, so printing adds nothing; the f64 formula in Rust is
//! good to ~1e-14°. [`TOLERANCE_DEG`] = 1e-9° is 50 times the sum of these, and ten
//! orders of magnitude below the degrees a wrong sign or a swapped axis would give.
//!
//! Azimuth is compared on the circle (359.9° and 0.1° are 0.2° apart). A direction
//! error δ moves the azimuth by δ / sin(zenith distance), so near the zenith it is
//! undefined; it is not compared within [`AZIMUTH_MIN_ZENITH_DISTANCE_DEG`] = 1° of
//! the zenith, where a 2e-11° table error could grow past 1e-9°. No row of the current
//! table is that close (the nearest is σ = 30°, H = 0: 5° from the zenith), and the
//! test counts the rows it compared so a skip cannot go unnoticed.

use feedtrack_control::frames::{Site, altitude_azimuth};
use feedtrack_control::trajectory::Track;

const TABLE: &str = include_str!("data/hadec_altaz_astropy.csv");
const HEADER: &str = "declination_deg,hour_angle_deg,altitude_deg,azimuth_deg";

/// Largest accepted difference in altitude and in azimuth, deg.
const TOLERANCE_DEG: f64 = 1e-9;
/// Azimuth is compared only for directions at least this far from the zenith, deg.
const AZIMUTH_MIN_ZENITH_DISTANCE_DEG: f64 = 1.0;

/// One row of the reference table, degrees as in the file.
#[derive(Debug, Clone, Copy)]
struct Row {
    declination_deg: f64,
    hour_angle_deg: f64,
    altitude_deg: f64,
    azimuth_deg: f64,
}

fn table() -> Vec<Row> {
    let mut lines = TABLE
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().expect("the table has a header");
    assert_eq!(header.trim(), HEADER, "unexpected columns");
    lines
        .map(|(n, line)| {
            let v: Vec<f64> = line
                .split(',')
                .map(|f| {
                    f.trim()
                        .parse()
                        .unwrap_or_else(|e| panic!("line {}: {f:?}: {e}", n + 1))
                })
                .collect();
            assert_eq!(v.len(), 4, "line {}: {line:?}", n + 1);
            assert!(
                (0.0..360.0).contains(&v[3]),
                "line {}: azimuth outside [0, 360)",
                n + 1
            );
            Row {
                declination_deg: v[0],
                hour_angle_deg: v[1],
                altitude_deg: v[2],
                azimuth_deg: v[3],
            }
        })
        .collect()
}

/// Distance between two angles on the circle, deg, in [0, 180].
fn circle_distance_deg(a: f64, b: f64) -> f64 {
    ((a - b + 180.0).rem_euclid(360.0) - 180.0).abs()
}

/// The largest differences seen, deg, and how many azimuths were compared.
#[derive(Debug, Default)]
struct Worst {
    altitude_deg: f64,
    azimuth_deg: f64,
    azimuths_compared: usize,
}

impl Worst {
    /// Compares one computed (altitude, azimuth), rad, with a table row.
    fn check(&mut self, row: &Row, altitude_rad: f64, azimuth_rad: f64, what: &str) {
        assert!(
            (0.0..std::f64::consts::TAU).contains(&azimuth_rad),
            "{what}: azimuth {azimuth_rad} rad outside [0, 2π) for {row:?}"
        );
        let d_alt = (altitude_rad.to_degrees() - row.altitude_deg).abs();
        assert!(
            d_alt <= TOLERANCE_DEG,
            "{what}: altitude {}° vs astropy {}° (off by {d_alt:e}°) for {row:?}",
            altitude_rad.to_degrees(),
            row.altitude_deg
        );
        self.altitude_deg = self.altitude_deg.max(d_alt);
        if 90.0 - row.altitude_deg >= AZIMUTH_MIN_ZENITH_DISTANCE_DEG {
            let d_az = circle_distance_deg(azimuth_rad.to_degrees(), row.azimuth_deg);
            assert!(
                d_az <= TOLERANCE_DEG,
                "{what}: azimuth {}° vs astropy {}° (off by {d_az:e}°) for {row:?}",
                azimuth_rad.to_degrees(),
                row.azimuth_deg
            );
            self.azimuth_deg = self.azimuth_deg.max(d_az);
            self.azimuths_compared += 1;
        }
    }
}

fn site() -> Site {
    let site = Site::fast_50m();
    assert_eq!(
        site.latitude_rad,
        25f64.to_radians(),
        "the table is for φ = 25°"
    );
    site
}

#[test]
fn source_direction_matches_astropy() {
    let site = site();
    let rows = table();
    assert_eq!(rows.len(), 47, "the table lost or gained rows");
    let mut worst = Worst::default();
    for row in &rows {
        let u = site.source_direction(
            row.declination_deg.to_radians(),
            row.hour_angle_deg.to_radians(),
        );
        let (alt, az) = altitude_azimuth(&u);
        worst.check(row, alt, az, "Site::source_direction");
    }
    assert_eq!(
        worst.azimuths_compared,
        rows.len(),
        "no row is near the zenith"
    );
    eprintln!(
        "largest difference from astropy over {} rows: {worst:?}",
        rows.len()
    );
}

#[test]
fn paper_track_matches_astropy_at_the_tabulated_hour_angles() {
    let track = Track::paper();
    let site = site();
    assert_eq!(track.site().latitude_rad, site.latitude_rad);
    let start = track.hour_angle_start_rad();
    let end = track.hour_angle_end_rad();
    let rate = (end - start) / track.duration_s();
    let mut worst = Worst::default();
    let mut compared = 0;
    for row in table() {
        let h = row.hour_angle_deg.to_radians();
        if row.declination_deg.to_radians() != track.declination_rad()
            || h < start.min(end)
            || h > start.max(end)
        {
            continue;
        }
        let t = (h - start) / rate;
        assert!(
            (0.0..=track.duration_s() * (1.0 + 1e-15)).contains(&t),
            "t = {t} s"
        );
        assert!(
            (track.hour_angle_at(t) - h).abs() < 1e-15,
            "hour angle at {t} s"
        );
        let (alt, az) = altitude_azimuth(&track.source_direction_at(t));
        worst.check(&row, alt, az, &format!("Track::paper at t = {t} s"));
        compared += 1;
    }
    assert_eq!(compared, 33, "σ = 30°, H = −8° … +8° in 0.5° steps");
    assert_eq!(worst.azimuths_compared, compared);
    eprintln!("largest difference from astropy along the paper track: {worst:?}");
}

/// The table itself tells east from west, so a mirrored convention (Y east instead of
/// west, or H positive to the east) cannot pass the comparisons above.
#[test]
fn table_tells_west_from_east() {
    let rows = table();
    let find = |h: f64| {
        *rows
            .iter()
            .find(|r| r.declination_deg == 30.0 && r.hour_angle_deg == h)
            .expect("paper track row")
    };
    let west = find(8.0);
    let east = find(-8.0);
    assert!(
        west.azimuth_deg > 180.0 && west.azimuth_deg < 360.0,
        "H = +8° is west of the meridian: azimuth {}°",
        west.azimuth_deg
    );
    assert!(
        east.azimuth_deg > 0.0 && east.azimuth_deg < 180.0,
        "H = −8° is east of the meridian: azimuth {}°",
        east.azimuth_deg
    );

    // The mirrored azimuth (Y flipped) misses the table by far more than the tolerance
    // wherever the source is off the meridian.
    let site = site();
    for row in rows.iter().filter(|r| r.hour_angle_deg.abs() >= 0.5) {
        let u = site.source_direction(
            row.declination_deg.to_radians(),
            row.hour_angle_deg.to_radians(),
        );
        let mirrored_deg =
            u.y.atan2(u.x)
                .rem_euclid(std::f64::consts::TAU)
                .to_degrees();
        let miss = circle_distance_deg(mirrored_deg, row.azimuth_deg);
        assert!(
            miss > 0.5,
            "a Y flip would go unnoticed at {row:?} (miss {miss}°)"
        );
    }
}
