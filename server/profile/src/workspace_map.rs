//! The workspace map: on a grid of the focal surface out to the largest zenith angle the
//! profile allows, whether the feed can be held there and by what margin, with the
//! limiting constraint named ([`feedtrack_control::workspace`]); `feedtrack workspace`
//! writes it as `workspace.json` and `workspace.svg`, `GET /api/v1/workspace` serves it.

use std::collections::BTreeMap;

use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::frames::{Site, altitude_azimuth, cabin_from_feed, feed_pose};
use feedtrack_control::stewart::Stewart;
use feedtrack_control::trajectory::Track;
use feedtrack_control::workspace::{Limit, check_cabin_pose};
use nalgebra::{Unit, Vector3};
use serde::Serialize;
use utoipa::ToSchema;

/// The grid's spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Between rings of equal zenith angle, deg.
    pub zenith_step_deg: f64,
    /// Between points on a ring, deg.
    pub azimuth_step_deg: f64,
}

impl Default for Grid {
    /// 1° rings, 5° apart on each: 2 881 points out to 40°.
    fn default() -> Self {
        Grid {
            zenith_step_deg: 1.0,
            azimuth_step_deg: 5.0,
        }
    }
}

/// The map.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct WorkspaceMap {
    /// The profile's name.
    pub profile: String,
    /// The grid's extent: `workspace.max_zenith_deg`.
    pub max_zenith_deg: f64,
    /// Between rings, deg.
    pub zenith_step_deg: f64,
    /// Between points on a ring, deg.
    pub azimuth_step_deg: f64,
    /// Every limit a point is checked against, in the order checked.
    pub limits: Vec<&'static str>,
    /// The grid's points, ring by ring from the zenith.
    pub points: Vec<MapPoint>,
    /// Points that pass every limit.
    pub feasible_points: usize,
    /// The paper's track (σ = 30°, H −8° to +8°) on the same axes, one point per
    /// half degree of hour angle.
    pub paper_track: Vec<TrackPoint>,
}

/// One point of the grid.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct MapPoint {
    /// The source's (and the feed axis's) zenith angle, deg.
    pub zenith_deg: f64,
    /// Its azimuth, deg from north towards east.
    pub azimuth_deg: f64,
    /// The feed's position, global frame, m.
    #[schema(value_type = Vec<f64>)]
    pub feed_m: [f64; 3],
    /// Whether every limit passes.
    pub feasible: bool,
    /// The limit with the least margin (the most violated when infeasible).
    pub limiting: &'static str,
    /// Its margin: the fraction of the limit in hand, negative when violated.
    pub margin: f64,
    /// Every limit's margin (`null`: not measured, because the cable statics failed).
    #[schema(value_type = std::collections::BTreeMap<String, Option<f64>>)]
    pub margins: BTreeMap<&'static str, Option<f64>>,
}

/// A point of the paper's track on the map.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrackPoint {
    /// Hour angle, deg.
    pub hour_angle_deg: f64,
    /// Zenith angle, deg.
    pub zenith_deg: f64,
    /// Azimuth, deg from north towards east.
    pub azimuth_deg: f64,
}

/// The direction to a source `zenith_deg` from the zenith at azimuth `azimuth_deg`
/// (from north towards east, as [`altitude_azimuth`] gives it; east is −y).
pub fn direction(zenith_deg: f64, azimuth_deg: f64) -> Unit<Vector3<f64>> {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Unit::new_normalize(Vector3::new(z.sin() * a.cos(), -z.sin() * a.sin(), z.cos()))
}

/// Checks one grid point: the feed under a source in that direction, its roll the
/// plan's (Eq. 2 with the global y axis), the platform at home.
pub fn check_point(
    site: &Site,
    config: &ControllerConfig,
    stewart: &Stewart,
    zenith_deg: f64,
    azimuth_deg: f64,
) -> MapPoint {
    let u = direction(zenith_deg, azimuth_deg);
    let limits = &config.workspace;
    let feed = feed_pose(site, &u, &Vector3::y());
    let mut margins = BTreeMap::new();
    let Ok(feed) = feed else {
        // Due west on the horizon only; never inside the grid.
        return MapPoint {
            zenith_deg,
            azimuth_deg,
            feed_m: [f64::NAN; 3],
            feasible: false,
            limiting: Limit::Zenith.name(),
            margin: -1.0,
            margins,
        };
    };
    let cabin = cabin_from_feed(&feed, &stewart.home);
    let m = check_cabin_pose(&config.cables, stewart, limits, &cabin, &stewart.home, None);
    let all = m.margins(limits);
    let (mut limiting, mut margin) = (Limit::Zenith.name(), f64::INFINITY);
    for x in all {
        let value = x.fraction.is_finite().then_some(x.fraction);
        margins.insert(x.limit.name(), value);
        if let Some(v) = value
            && v < margin
        {
            (limiting, margin) = (x.limit.name(), v);
        }
    }
    let p = feed.translation.vector;
    MapPoint {
        zenith_deg,
        azimuth_deg,
        feed_m: [p.x, p.y, p.z],
        feasible: m.first_failure(limits).is_none(),
        limiting,
        margin,
        margins,
    }
}

/// Computes the map; `progress` hears the fraction done after each ring.
pub fn compute(
    profile_name: &str,
    site: &Site,
    config: &ControllerConfig,
    grid: Grid,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<WorkspaceMap> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(grid.zenith_step_deg) && positive(grid.azimuth_step_deg)) {
        anyhow::bail!("grid steps must be positive numbers of degrees");
    }
    let stewart = Stewart::new(&config.stewart);
    let max_zenith_deg = config.workspace.max_zenith_rad.to_degrees();
    let rings = (max_zenith_deg / grid.zenith_step_deg).floor() as usize;
    let per_ring = (360.0 / grid.azimuth_step_deg).round().max(1.0) as usize;
    let mut points = Vec::with_capacity(1 + rings * per_ring);
    points.push(check_point(site, config, &stewart, 0.0, 0.0));
    for ring in 1..=rings {
        let zenith = ring as f64 * grid.zenith_step_deg;
        for k in 0..per_ring {
            let azimuth = k as f64 * 360.0 / per_ring as f64;
            points.push(check_point(site, config, &stewart, zenith, azimuth));
        }
        progress(ring as f64 / rings.max(1) as f64);
    }
    let paper = Track::paper();
    let paper_track = (0..=32)
        .map(|k| {
            let h = -8.0 + 0.5 * k as f64;
            let u = site.source_direction(paper.declination_rad(), h.to_radians());
            let (altitude, azimuth) = altitude_azimuth(&u);
            TrackPoint {
                hour_angle_deg: h,
                zenith_deg: 90.0 - altitude.to_degrees(),
                azimuth_deg: azimuth.to_degrees().rem_euclid(360.0),
            }
        })
        .collect();
    Ok(WorkspaceMap {
        profile: profile_name.to_string(),
        max_zenith_deg,
        zenith_step_deg: grid.zenith_step_deg,
        azimuth_step_deg: grid.azimuth_step_deg,
        limits: Limit::ALL.iter().map(|l| l.name()).collect(),
        feasible_points: points.iter().filter(|p| p.feasible).count(),
        points,
        paper_track,
    })
}

/// Fill colour of each limit on the map.
fn colour(limit: &str) -> &'static str {
    match limit {
        "zenith angle" => "#9e9e9e",
        "cable workspace" => "#7b1fa2",
        "cable tension low" => "#1976d2",
        "cable tension high" => "#d32f2f",
        "cable clearance" => "#f57c00",
        "cable and cabin shell" => "#5d4037",
        "tracker range" => "#fbc02d",
        _ => "#c2185b",
    }
}

impl WorkspaceMap {
    /// The map as an SVG: seen from above, north up and east to the right, one dot a
    /// grid point — green, paler where the margin is smaller, or the colour of the
    /// limit that fails — with the paper's track drawn over it.
    pub fn to_svg(&self) -> String {
        let (size, pad) = (640.0, 40.0);
        let (cx, cy) = (pad + size / 2.0, pad + size / 2.0);
        let scale = size / 2.0 / self.max_zenith_deg.max(1e-9);
        let at = |zenith: f64, azimuth: f64| {
            let (r, a) = (zenith * scale, azimuth.to_radians());
            (cx + r * a.sin(), cy - r * a.cos())
        };
        let width = size + 2.0 * pad + 220.0;
        let mut svg = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{pad}\" y=\"24\" font-size=\"15\">Workspace of {name}: {n} of {total} points feasible (zenith to {max:.0}°)</text>\n",
            h = size + 2.0 * pad,
            name = xml(&self.profile),
            n = self.feasible_points,
            total = self.points.len(),
            max = self.max_zenith_deg
        );
        let mut ring = 10.0;
        while ring <= self.max_zenith_deg + 1e-9 {
            svg += &format!(
                "<circle cx=\"{cx}\" cy=\"{cy}\" r=\"{:.1}\" fill=\"none\" stroke=\"#bbb\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"#777\">{ring:.0}°</text>\n",
                ring * scale,
                cx + 3.0,
                cy - ring * scale + 12.0
            );
            ring += 10.0;
        }
        for (label, az) in [("N", 0.0), ("E", 90.0), ("S", 180.0), ("W", 270.0)] {
            let (x, y) = at(self.max_zenith_deg * 1.06, az);
            svg += &format!(
                "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{label}</text>\n",
                y + 4.0
            );
        }
        let dot = (self.zenith_step_deg * scale * 0.45).clamp(1.5, 6.0);
        for p in &self.points {
            let (x, y) = at(p.zenith_deg, p.azimuth_deg);
            let fill = if p.feasible {
                let shade = p.margin.clamp(0.0, 1.0);
                format!("rgba(46,125,50,{:.2})", 0.25 + 0.75 * shade)
            } else {
                colour(p.limiting).to_string()
            };
            svg += &format!(
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{dot:.1}\" fill=\"{fill}\"><title>{:.0}° from zenith, azimuth {:.0}°: {} ({} {:+.2})</title></circle>\n",
                p.zenith_deg,
                p.azimuth_deg,
                if p.feasible { "feasible" } else { "infeasible" },
                p.limiting,
                p.margin
            );
        }
        let path: Vec<String> = self
            .paper_track
            .iter()
            .map(|t| {
                let (x, y) = at(t.zenith_deg, t.azimuth_deg);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        svg += &format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"black\" stroke-width=\"2.5\"/>\n",
            path.join(" ")
        );
        let lx = size + 2.0 * pad;
        let mut ly = 60.0;
        svg += &format!("<text x=\"{lx}\" y=\"{ly}\">feasible (paler: less margin)</text>\n");
        svg += &format!(
            "<circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"rgb(46,125,50)\"/>\n",
            lx - 10.0,
            ly - 4.0
        );
        for limit in &self.limits {
            ly += 20.0;
            svg += &format!(
                "<circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"{}\"/><text x=\"{lx}\" y=\"{ly}\">{limit}</text>\n",
                lx - 10.0,
                ly - 4.0,
                colour(limit)
            );
        }
        ly += 24.0;
        svg += &format!(
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\" stroke-width=\"2.5\"/><text x=\"{lx}\" y=\"{ly}\">the paper's track</text>\n",
            lx - 18.0,
            ly - 4.0,
            lx - 2.0,
            ly - 4.0
        );
        svg += "</svg>\n";
        svg
    }
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use feedtrack_control::cable_robot::Wrench;

    #[test]
    fn the_papers_track_lies_in_the_feasible_region_of_the_shipped_profile() {
        let profile = crate::Profile::default_sim();
        let config = profile.controller_config().unwrap();
        let site = profile.site();
        let stewart = Stewart::new(&config.stewart);
        let map = compute(&profile.name, &site, &config, Grid::default(), |_| {}).unwrap();
        assert_eq!(map.points.len(), 1 + 40 * 72);
        assert!(map.feasible_points > 0 && map.feasible_points < map.points.len());
        // Every direction of the paper's track, checked as a map point, is feasible.
        for t in &map.paper_track {
            let p = check_point(&site, &config, &stewart, t.zenith_deg, t.azimuth_deg);
            assert!(
                p.feasible,
                "H {}: {} {:+.3}",
                t.hour_angle_deg, p.limiting, p.margin
            );
        }
        // And the map's own directions agree with the track's: the direction at the
        // track's zenith angle and azimuth is the track's source direction.
        let track = Track::paper();
        let u = site.source_direction(track.declination_rad(), (-8f64).to_radians());
        let t = &map.paper_track[0];
        assert!(
            (direction(t.zenith_deg, t.azimuth_deg).into_inner() - u.into_inner()).norm() < 1e-12
        );
    }

    #[test]
    fn a_point_whose_cable_goes_slack_is_marked_with_the_tension_limit() {
        let profile = crate::Profile::default_sim();
        let config = profile.controller_config().unwrap();
        let site = profile.site();
        let stewart = Stewart::new(&config.stewart);
        // 24° from the zenith towards azimuth 120° (east-south-east).
        let (zenith, azimuth) = (24.0, 120.0);
        let p = check_point(&site, &config, &stewart, zenith, azimuth);
        // Independently: the sag-aware statics of that cabin pose, from the control
        // crate, with a cable under the profile's minimum tension.
        let feed = feed_pose(&site, &direction(zenith, azimuth), &Vector3::y()).unwrap();
        let cabin = cabin_from_feed(&feed, &stewart.home);
        let statics = config
            .cables
            .sag_compensated(&cabin, &Wrench::zeros(), None)
            .unwrap();
        let slackest = statics.tensions_n.min();
        assert!(slackest < config.workspace.min_tension_n, "{slackest} N");
        assert!(!p.feasible);
        assert_eq!(p.limiting, "cable tension low", "{:?}", p.margins);
        let expected = (slackest - config.workspace.min_tension_n) / config.workspace.min_tension_n;
        assert!((p.margins["cable tension low"].unwrap() - expected).abs() < 1e-9);
    }
}
