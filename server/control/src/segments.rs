//! Closest approach of straight segments and of polylines: the legs of the Stewart
//! platform, and the cables as their sagging curves.

use nalgebra::Point3;

/// The smallest distance between the segments `a` and `b`, m. Minimises
/// |a₀ + s·(a₁ − a₀) − b₀ − t·(b₁ − b₀)| over s, t in [0, 1]: the unconstrained
/// minimum in s clamped, t from it, then s again from the clamped t (exact for two
/// segments, parallel ones included).
pub fn segment_distance(a: (Point3<f64>, Point3<f64>), b: (Point3<f64>, Point3<f64>)) -> f64 {
    let d1 = a.1 - a.0;
    let d2 = b.1 - b.0;
    let r = a.0 - b.0;
    let (aa, ee, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (c, bb) = (d1.dot(&r), d1.dot(&d2));
    let denominator = aa * ee - bb * bb;
    // Parallel (or degenerate) segments: any s is as good; start from a₀.
    let mut s = if denominator > 1e-12 * aa * ee {
        ((bb * f - c * ee) / denominator).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (bb * s + f) / ee;
    if t < 0.0 {
        t = 0.0;
        s = (-c / aa).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((bb - c) / aa).clamp(0.0, 1.0);
    }
    ((a.0 + d1 * s) - (b.0 + d2 * t)).norm()
}

/// The smallest distance between the polylines `a` and `b` (each at least two points),
/// m, with the index of the segment of each where it is met.
pub fn polyline_distance(a: &[Point3<f64>], b: &[Point3<f64>]) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for i in 0..a.len().saturating_sub(1) {
        for j in 0..b.len().saturating_sub(1) {
            let d = segment_distance((a[i], a[i + 1]), (b[j], b[j + 1]));
            if d.is_nan() || d < best.0 {
                best = (d, i, j);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    #[test]
    fn skew_parallel_and_end_cases_have_their_textbook_distances() {
        // Skew lines 1 m apart, closest inside both segments.
        let d = segment_distance(
            (p(-1.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
            (p(0.0, -1.0, 1.0), p(0.0, 1.0, 1.0)),
        );
        assert!((d - 1.0).abs() < 1e-15);
        // Parallel, overlapping: the offset.
        let d = segment_distance(
            (p(0.0, 0.0, 0.0), p(2.0, 0.0, 0.0)),
            (p(1.0, 0.5, 0.0), p(3.0, 0.5, 0.0)),
        );
        assert!((d - 0.5).abs() < 1e-15);
        // Collinear, apart: the gap between the ends.
        let d = segment_distance(
            (p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
            (p(3.0, 0.0, 0.0), p(4.0, 0.0, 0.0)),
        );
        assert!((d - 2.0).abs() < 1e-15);
        // Crossing: zero.
        let d = segment_distance(
            (p(-1.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
            (p(0.0, -1.0, 0.0), p(0.0, 1.0, 0.0)),
        );
        assert!(d.abs() < 1e-15);
        // The lines' closest points lie beyond one segment's end: end point to segment.
        let d = segment_distance(
            (p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
            (p(2.0, -1.0, 1.0), p(2.0, 1.0, 1.0)),
        );
        assert!((d - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn polylines_meet_where_their_segments_do() {
        let a = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(2.0, 0.0, 0.0)];
        let b = [p(0.0, 3.0, 0.0), p(1.5, 0.25, 0.0), p(3.0, 3.0, 0.0)];
        let (d, i, j) = polyline_distance(&a, &b);
        assert!((d - 0.25).abs() < 1e-15 && i == 1 && j <= 1, "{d} {i} {j}");
    }
}
