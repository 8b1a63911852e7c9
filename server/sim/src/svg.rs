//! Line plots as self-contained SVG files: axes with round-number ticks, a legend, and
//! dashed reference lines (the specification). No fonts or scripts are loaded.

use std::fmt::Write;

/// One curve.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Stroke colour (CSS).
    pub color: &'static str,
    /// (x, y) points in data units; non-finite points break the line.
    pub points: Vec<(f64, f64)>,
}

/// A horizontal reference line.
pub struct Reference {
    /// Label drawn at its right end.
    pub label: String,
    /// Its y value in data units.
    pub y: f64,
}

/// A plot.
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Reference lines.
    pub references: Vec<Reference>,
}

/// Colours for successive curves, distinguishable in print and for common colour
/// blindness.
pub const PALETTE: [&str; 6] = [
    "#1b6ca8", "#d1495b", "#2a9d8f", "#e9a03b", "#6d597a", "#444444",
];

const WIDTH: f64 = 900.0;
const HEIGHT: f64 = 420.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 170.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 55.0;

/// Round tick positions covering [lo, hi], about `target` of them.
fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let raw = span / target as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn label(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Plot {
    /// Renders the plot.
    pub fn to_svg(&self) -> String {
        let finite = |v: &f64| v.is_finite();
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .filter(finite);
        let data_ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(finite);
        let peak = data_ys.clone().fold(0.0f64, |m, v| m.max(v.abs()));
        // A reference far outside the data would flatten the curves to a line: it is
        // named instead of drawn.
        let (shown, off_scale): (Vec<&Reference>, Vec<&Reference>) = self
            .references
            .iter()
            .partition(|r| peak == 0.0 || r.y.abs() <= 3.0 * peak);
        let ys = data_ys.chain(shown.iter().map(|r| r.y));
        let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
        if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
            (y0, y1) = if y0.is_finite() {
                (y0 - 1.0, y0 + 1.0)
            } else {
                (0.0, 1.0)
            };
        }
        let pad = 0.05 * (y1 - y0);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let pw = WIDTH - LEFT - RIGHT;
        let ph = HEIGHT - TOP - BOTTOM;
        let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| TOP + (y1 - y) / (y1 - y0) * ph;

        let mut svg = String::new();
        let _ = write!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" height="{HEIGHT}" font-family="sans-serif" font-size="12">"#
        );
        let _ = write!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = write!(
            svg,
            r#"<text x="{}" y="22" font-size="15" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            escape(&self.title)
        );
        for t in ticks(x0, x1, 8) {
            let x = sx(t);
            let _ = write!(
                svg,
                r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#e4e4e4"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                TOP + ph,
                TOP + ph + 16.0,
                label(t)
            );
        }
        for t in ticks(y0, y1, 6) {
            let y = sy(t);
            let _ = write!(
                svg,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                LEFT + pw,
                LEFT - 6.0,
                y + 4.0,
                label(t)
            );
        }
        let _ = write!(
            svg,
            r##"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="#888"/>"##
        );
        let _ = write!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            HEIGHT - 14.0,
            escape(&self.x_label)
        );
        let _ = write!(
            svg,
            r#"<text transform="translate(20 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            TOP + ph / 2.0,
            escape(&self.y_label)
        );
        for r in &shown {
            let y = sy(r.y);
            let _ = write!(
                svg,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#b00020" stroke-dasharray="6 4"/><text x="{:.1}" y="{:.1}" fill="#b00020">{}</text>"##,
                LEFT + pw,
                LEFT + 6.0,
                y - 5.0,
                escape(&r.label)
            );
        }
        for (k, r) in off_scale.iter().enumerate() {
            let _ = write!(
                svg,
                r##"<text x="{:.1}" y="{:.1}" fill="#b00020">{} (above the plotted range)</text>"##,
                LEFT + 6.0,
                TOP + 16.0 + 16.0 * k as f64,
                escape(&r.label)
            );
        }
        for (k, s) in self.series.iter().enumerate() {
            let mut d = String::new();
            let mut pen_down = false;
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    let _ = write!(
                        d,
                        "{}{:.1},{:.1}",
                        if pen_down { 'L' } else { 'M' },
                        sx(x),
                        sy(y)
                    );
                    pen_down = true;
                } else {
                    pen_down = false;
                }
            }
            let _ = write!(
                svg,
                r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.3"/>"#,
                s.color
            );
            let ly = TOP + 14.0 + 18.0 * k as f64;
            let lx = LEFT + pw + 12.0;
            let _ = write!(
                svg,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{}" stroke-width="3"/><text x="{}" y="{}">{}</text>"#,
                lx + 18.0,
                s.color,
                lx + 24.0,
                ly + 4.0,
                escape(&s.name)
            );
        }
        svg.push_str("</svg>\n");
        svg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(-0.013, 0.042, 6);
        let expected = [-0.01, 0.0, 0.01, 0.02, 0.03, 0.04];
        assert_eq!(t.len(), expected.len(), "{t:?}");
        for (a, b) in t.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
    }

    #[test]
    fn a_plot_is_well_formed_and_breaks_at_nan() {
        let plot = Plot {
            title: "a < b".into(),
            x_label: "t [s]".into(),
            y_label: "e [mm]".into(),
            series: vec![Series {
                name: "feed".into(),
                color: PALETTE[0],
                points: vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)],
            }],
            references: vec![Reference {
                label: "spec 4 mm".into(),
                y: 4.0,
            }],
        };
        let svg = plot.to_svg();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains("a &lt; b"));
        // Two sub-paths: one move before the NaN, one after.
        let path = svg.split("<path d=\"").nth(1).unwrap();
        let d = &path[..path.find('"').unwrap()];
        assert_eq!(d.matches('M').count(), 2, "{d}");
        assert!(svg.contains("stroke-dasharray"));
    }

    #[test]
    fn a_reference_far_above_the_data_is_named_not_drawn() {
        let plot = Plot {
            title: "feed".into(),
            x_label: "t [s]".into(),
            y_label: "e [mm]".into(),
            series: vec![Series {
                name: "feed".into(),
                color: PALETTE[0],
                points: vec![(0.0, 0.05), (1.0, 0.1)],
            }],
            references: vec![Reference {
                label: "spec 4 mm".into(),
                y: 4.0,
            }],
        };
        let svg = plot.to_svg();
        assert!(!svg.contains("stroke-dasharray"));
        assert!(svg.contains("spec 4 mm (above the plotted range)"));
    }
}
