//! The Stewart layout can be built: over a dense sample of its task space no two leg
//! axes come closer than an actuator body plus the clearance, and no joint turns past
//! its limit. Distances and angles here are computed independently of
//! `Stewart::margins` — the closest approach of two segments by golden-section search
//! on the distance from a point of one to the other (a convex function of the point's
//! parameter), joint angles by `acos` — and the library's figures are checked against
//! them. The same sample finds the old crossed layout's legs intersecting.

use feedtrack_control::Pose;
use feedtrack_control::hexapod::Pairing;
use feedtrack_control::stewart::{Joint, Stewart, StewartConfig, StewartError};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// Distance from `p` to the segment `a`–`b`, m.
fn point_to_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}

/// Smallest distance between the segments `a` and `b`: golden-section search over the
/// parameter along `a`, to 1e-12 of its length.
fn segment_distance_reference(a: (Point3<f64>, Point3<f64>), b: (Point3<f64>, Point3<f64>)) -> f64 {
    let f = |s: f64| point_to_segment(&(a.0 + (a.1 - a.0) * s), &b.0, &b.1);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    while hi - lo > 1e-12 {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    f(0.0).min(f(1.0)).min(f((lo + hi) / 2.0))
}

/// The joints of leg `i` (base in the cabin frame, platform joint carried by `pose`).
fn leg(s: &Stewart, pose: &Pose, i: usize) -> (Point3<f64>, Point3<f64>) {
    (s.geometry.base[i], pose * s.geometry.platform[i])
}

/// Smallest axis distance over the 15 pairs at `pose`, with the pair (1-based).
fn closest_reference(s: &Stewart, pose: &Pose) -> (f64, [u8; 2]) {
    let mut best = (f64::INFINITY, [0, 0]);
    for i in 0..6 {
        for j in i + 1..6 {
            let d = segment_distance_reference(leg(s, pose, i), leg(s, pose, j));
            if d < best.0 {
                best = (d, [i as u8 + 1, j as u8 + 1]);
            }
        }
    }
    best
}

/// Largest universal and spherical joint angles at `pose`, rad: each leg's direction
/// against its direction at home, in the cabin and in the platform frame.
fn joint_angles_reference(s: &Stewart, pose: &Pose) -> (f64, f64) {
    let angle = |u: Vector3<f64>, v: Vector3<f64>| {
        (u.dot(&v) / (u.norm() * v.norm())).clamp(-1.0, 1.0).acos()
    };
    let (mut universal, mut spherical) = (0f64, 0f64);
    for i in 0..6 {
        let (b, p) = leg(s, pose, i);
        let (b0, p0) = leg(s, &s.home, i);
        universal = universal.max(angle(p - b, p0 - b0));
        let in_platform = pose.rotation.inverse() * (b - p);
        let at_home = s.home.rotation.inverse() * (b0 - p0);
        spherical = spherical.max(angle(in_platform, at_home));
    }
    (universal, spherical)
}

/// `n` roughly even directions on the unit sphere (a Fibonacci lattice).
fn fibonacci_directions(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * k as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// The dense task-space sample: centres at home, on spheres of 25, 50 and 75 mm in
/// 60 directions and on the 75 mm sphere in 240 more; each untilted and tilted by
/// half and the whole of `tilt_rad` about 24 axes.
fn dense_sample(s: &Stewart, tilt_rad: f64) -> Vec<Pose> {
    let r = s.workspace_radius_m;
    let mut centres = vec![Vector3::zeros()];
    for f in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
        centres.extend(fibonacci_directions(60).into_iter().map(|d| d * (f * r)));
    }
    centres.extend(fibonacci_directions(240).into_iter().map(|d| d * r));
    let mut tilts = vec![Vector3::zeros()];
    for f in [0.5, 1.0] {
        tilts.extend(
            fibonacci_directions(24)
                .into_iter()
                .map(|d| d * (f * tilt_rad)),
        );
    }
    let mut poses = Vec::new();
    for c in &centres {
        for t in &tilts {
            poses.push(Pose::from_parts(
                Translation3::from(s.home.translation.vector + c),
                UnitQuaternion::from_scaled_axis(*t),
            ));
        }
    }
    poses
}

fn stewart_with(pairing: Pairing) -> Stewart {
    Stewart::new(&StewartConfig {
        pairing,
        ..StewartConfig::default()
    })
}

#[test]
fn the_chosen_layout_keeps_its_legs_apart_over_the_whole_task_space() {
    let s = Stewart::new(&StewartConfig::default());
    let need = s.leg_diameter_m + s.min_clearance_m;
    let (mut worst, mut worst_pair) = (f64::INFINITY, [0, 0]);
    let (mut universal, mut spherical) = (0f64, 0f64);
    let poses = dense_sample(&s, s.task_tilt_rad);
    for pose in &poses {
        let (d, pair) = closest_reference(&s, pose);
        // The library's closest approach is the reference's, to rounding.
        let m = s.margins(pose);
        assert!(
            (m.closest.distance_m - d).abs() < 1e-9,
            "library {} m, reference {d} m at {pose}",
            m.closest.distance_m
        );
        // acos loses half the digits near 0 (its error there is ~1e-8 rad).
        let (u, sp) = joint_angles_reference(&s, pose);
        assert!(
            (m.universal.1 - u).abs() < 1e-7 && (m.spherical.1 - sp).abs() < 1e-7,
            "universal {} vs {u}, spherical {} vs {sp}",
            m.universal.1,
            m.spherical.1
        );
        if d < worst {
            (worst, worst_pair) = (d, pair);
        }
        universal = universal.max(u);
        spherical = spherical.max(sp);
    }
    println!(
        "{} poses: closest axes {:.1} mm (legs {} and {}), need {:.1} mm; joints up to {:.1}° universal, {:.1}° spherical",
        poses.len(),
        worst * 1e3,
        worst_pair[0],
        worst_pair[1],
        need * 1e3,
        universal.to_degrees(),
        spherical.to_degrees()
    );
    assert!(worst >= need, "legs {worst_pair:?} only {worst} m apart");
    assert!(universal <= s.universal_joint_limit_rad);
    assert!(spherical <= s.spherical_joint_limit_rad);
    assert!(s.check_task_space().is_ok());
}

#[test]
fn the_old_crossed_layout_has_intersecting_legs() {
    let s = stewart_with(Pairing::BetweenNextFirst);
    // At home the two legs of each base pair meet (0 mm), as under any translation.
    let (d, _) = closest_reference(&s, &s.home);
    assert!(d < 1e-9, "home: {d} m");
    let worst = dense_sample(&s, s.task_tilt_rad)
        .iter()
        .map(|p| closest_reference(&s, p).0)
        .fold(f64::INFINITY, f64::min);
    assert!(worst < s.leg_diameter_m + s.min_clearance_m);
    // And the library refuses it, naming the legs.
    match s.check_task_space() {
        Err(StewartError::Clearance { legs, gap_m, .. }) => {
            assert!(gap_m < 0.0, "{legs:?} {gap_m}");
        }
        other => panic!("expected a clearance refusal, got {other:?}"),
    }
}

#[test]
fn a_layout_whose_pair_crosses_is_refused_and_one_that_can_be_built_is_not() {
    // Every pairing the family allows is either refused for its task space, or clear
    // of it by the independent measure.
    let mut buildable = Vec::new();
    for pairing in Pairing::ALL {
        let s = stewart_with(pairing);
        let need = s.leg_diameter_m + s.min_clearance_m;
        let worst = s
            .task_space_samples()
            .iter()
            .map(|p| closest_reference(&s, p).0)
            .fold(f64::INFINITY, f64::min);
        match s.check_task_space() {
            Ok(_) => {
                assert!(worst >= need, "{pairing}: accepted at {worst} m");
                buildable.push(pairing);
            }
            Err(e) => println!("{pairing}: {e}"),
        }
    }
    println!("buildable: {buildable:?}");
    assert!(buildable.contains(&StewartConfig::default().pairing));
    assert!(!buildable.contains(&Pairing::BetweenNextFirst));
    assert!(!buildable.contains(&Pairing::FacingSecond));
}

#[test]
fn a_pose_past_a_joint_limit_or_the_clearance_is_refused_naming_it() {
    let s = Stewart::new(&StewartConfig::default());
    // Tilted 30° about x the platform centre is at home, but its joints bind.
    let tilted = Pose::from_parts(
        Translation3::from(s.home.translation.vector),
        UnitQuaternion::from_scaled_axis(Vector3::new(30f64.to_radians(), 0.0, 0.0)),
    );
    match s.legs_for(&tilted) {
        Err(StewartError::JointAngle {
            joint,
            angle_rad,
            limit_rad,
            ..
        }) => {
            assert!(angle_rad > limit_rad, "{joint} {angle_rad}");
        }
        Err(StewartError::Clearance { .. }) | Err(StewartError::Stroke { .. }) => {}
        other => panic!("expected a refusal, got {other:?}"),
    }
    // With fat actuators the home pose itself is refused for clearance.
    let fat = Stewart::new(&StewartConfig {
        leg_diameter_m: 0.2,
        ..StewartConfig::default()
    });
    assert!(matches!(
        fat.legs_for(&fat.home),
        Err(StewartError::Clearance { .. })
    ));
    // And a spherical limit of 1° refuses a 3° yaw.
    let stiff = Stewart::new(&StewartConfig {
        spherical_joint_limit_rad: 1f64.to_radians(),
        ..StewartConfig::default()
    });
    let yawed = Pose::from_parts(
        Translation3::from(s.home.translation.vector),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 3f64.to_radians())),
    );
    assert!(matches!(
        stiff.legs_for(&yawed),
        Err(StewartError::JointAngle {
            joint: Joint::Spherical,
            ..
        })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Whatever `check_pose` accepts satisfies every limit by the independent measures;
    /// the poses range past the task space, so refusals are exercised too.
    #[test]
    fn no_accepted_pose_violates_a_limit(
        dx in -0.1f64..0.1, dy in -0.1f64..0.1, dz in -0.1f64..0.1,
        rx in -0.3f64..0.3, ry in -0.3f64..0.3, rz in -0.3f64..0.3,
    ) {
        let s = Stewart::new(&StewartConfig::default());
        let pose = Pose::from_parts(
            Translation3::from(s.home.translation.vector + Vector3::new(dx, dy, dz)),
            UnitQuaternion::from_scaled_axis(Vector3::new(rx, ry, rz)),
        );
        if let Ok((lengths, _)) = s.check_pose(&pose) {
            prop_assert!(Vector3::new(dx, dy, dz).norm() <= s.workspace_radius_m);
            for i in 0..6 {
                let (b, p) = leg(&s, &pose, i);
                let l = (p - b).norm();
                prop_assert!((l - lengths[i]).abs() < 1e-12);
                prop_assert!(l >= s.min_length_m && l <= s.max_length_m);
            }
            let (d, _) = closest_reference(&s, &pose);
            prop_assert!(d - s.leg_diameter_m >= s.min_clearance_m - 1e-12, "gap {}", d);
            let (u, sp) = joint_angles_reference(&s, &pose);
            prop_assert!(u <= s.universal_joint_limit_rad + 1e-12);
            prop_assert!(sp <= s.spherical_joint_limit_rad + 1e-12);
        }
    }
}
