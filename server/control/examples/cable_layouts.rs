//! The cable attachment layouts compared in `docs/CONTROL.md`: along the paper's track
//! and on the focal surface out to the build's zenith angle, the smallest gap between
//! two cables (as their sagging curves), the angle at which cables leave the shell,
//! the tension range and the wrench matrix's condition number.
//!
//! `cargo run --release -p feedtrack-control --example cable_layouts`

use feedtrack_control::cable_robot::{
    CableRobot, CableRobotGeometry, condition_number, scale_moment_rows,
};
use feedtrack_control::frames::{Site, cabin_from_feed, feed_pose};
use feedtrack_control::stewart::{Stewart, StewartConfig};
use feedtrack_control::trajectory::Track;
use feedtrack_control::workspace::{WorkspaceLimits, check_cabin_pose};
use nalgebra::{Unit, Vector3};

fn main() {
    let stewart = Stewart::new(&StewartConfig::default());
    let limits = WorkspaceLimits::fifty_metre_model();
    let track = Track::paper();
    let site = Site::fast_50m();
    // (name, even ring (radius, height), odd ring), m; every ring on the Ø 1 m dome.
    let on_dome = |h: f64| ((0.25 - h * h).sqrt(), h);
    let layouts = [
        ("one ring at 0.218 m", on_dome(0.218), on_dome(0.218)),
        ("rings at 0.25 / 0.10 m", on_dome(0.25), on_dome(0.10)),
        ("rings at 0.25 / 0.125 m", on_dome(0.25), on_dome(0.125)),
        ("rings at 0.25 / 0.15 m", on_dome(0.25), on_dome(0.15)),
        ("rings at 0.27 / 0.12 m", on_dome(0.27), on_dome(0.12)),
        ("rings at 0.22 / 0.10 m", on_dome(0.22), on_dome(0.10)),
        ("rings at 0.30 / 0.15 m", on_dome(0.30), on_dome(0.15)),
        ("rings at 0.35 / 0.15 m", on_dome(0.35), on_dome(0.15)),
    ];
    println!(
        "| layout | where | smallest cable gap (mm) | smallest shell angle (deg) | tension min–max (N) | min/mean | condition max |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (name, even, odd) in layouts {
        let cables = CableRobot {
            geometry: CableRobotGeometry::crossed_rings(25.0, 31.36, [even, odd]),
            ..CableRobot::fifty_metre_model()
        };
        let track_poses: Vec<_> = (0..=91)
            .map(|k| track.nominal_cabin_pose_at(k as f64 * 10.0, &stewart.home))
            .collect();
        let mut surface = Vec::new();
        for zenith_deg in (0..=40).step_by(5) {
            for azimuth_deg in (0..360).step_by(15) {
                let (z, a) = (
                    f64::from(zenith_deg).to_radians(),
                    f64::from(azimuth_deg).to_radians(),
                );
                let u = Unit::new_normalize(Vector3::new(
                    z.sin() * a.cos(),
                    z.sin() * a.sin(),
                    z.cos(),
                ));
                let feed = feed_pose(&site, &u, &Vector3::y()).expect("above the horizon");
                surface.push(cabin_from_feed(&feed, &stewart.home));
            }
        }
        for (place, poses) in [
            ("paper's track", &track_poses),
            ("focal surface ≤ 40°", &surface),
        ] {
            let (mut gap, mut shell, mut t_lo, mut t_hi, mut ratio, mut cond) = (
                f64::INFINITY,
                f64::INFINITY,
                f64::INFINITY,
                0f64,
                f64::INFINITY,
                0f64,
            );
            let mut unsolved = 0;
            for pose in poses.iter() {
                let m = check_cabin_pose(&cables, &stewart, &limits, pose, &stewart.home, None);
                let Some(statics) = m.statics else {
                    unsolved += 1;
                    continue;
                };
                gap = gap.min(m.cable_gap.1);
                shell = shell.min(m.shell_angle.1);
                t_lo = t_lo.min(statics.tensions_n.min());
                t_hi = t_hi.max(statics.anchor_tensions_n.max());
                ratio = ratio.min(statics.tensions_n.min() / statics.tensions_n.mean());
                let w = scale_moment_rows(&cables.wrench_matrix(pose), even.0);
                cond = cond.max(condition_number(&w));
            }
            let note = if unsolved > 0 {
                format!(" ({unsolved} of {} poses without a balance)", poses.len())
            } else {
                String::new()
            };
            println!(
                "| {name} | {place}{note} | {:.0} | {:.1} | {t_lo:.0}–{t_hi:.0} | {ratio:.2} | {cond:.2} |",
                gap * 1e3,
                shell.to_degrees()
            );
        }
    }
}
