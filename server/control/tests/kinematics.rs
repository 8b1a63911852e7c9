//! Stewart-platform kinematics against independent references: IK∘FK = identity,
//! the analytic Jacobian against finite differences of the inverse kinematics, the
//! geometry's figures from the paper's field model (the shipped profile).

use feedtrack_control::Pose;
use feedtrack_control::hexapod::{HexapodGeometry, KinematicsError, NewtonSettings};
use feedtrack_control::stewart::{Stewart, StewartConfig, StewartError};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn stewart() -> Stewart {
    Stewart::new(&StewartConfig::default())
}

/// A pose `offset_m` from home (cabin frame) rotated by `rotation_vector_rad`.
fn pose_near_home(s: &Stewart, offset_m: Vector3<f64>, rotation_vector_rad: Vector3<f64>) -> Pose {
    Pose::from_parts(
        Translation3::from(s.home.translation.vector + offset_m),
        UnitQuaternion::from_scaled_axis(rotation_vector_rad),
    )
}

fn pose_distance(a: &Pose, b: &Pose) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dp, dr)
}

#[test]
fn home_leg_length_and_conditioning_match_the_design() {
    let s = stewart();
    let legs = s.geometry.inverse(&s.home);
    for l in legs.iter() {
        // V legs: √((0.36·cos 43.5° − 0.14·cos 15.5°)² + (0.36·sin 43.5° − 0.14·sin 15.5°)² + 0.63²)
        let expected = ((0.36 * 43.5f64.to_radians().cos() - 0.14 * 15.5f64.to_radians().cos())
            .powi(2)
            + (0.36 * 43.5f64.to_radians().sin() - 0.14 * 15.5f64.to_radians().sin()).powi(2)
            + 0.63f64.powi(2))
        .sqrt();
        assert!((l - expected).abs() < 1e-12, "home leg {l} vs {expected}");
        assert!((l - 0.6761).abs() < 1e-4, "home leg {l}");
    }
    let v = s.geometry.condition_number(&s.home, 0.14);
    // The near-radial pairing (platform pairs between the base pairs, each base joint
    // to the joint 1° from it): the other layout whose legs do not touch.
    let nearest = Stewart::new(&StewartConfig {
        pairing: feedtrack_control::hexapod::Pairing::BetweenPreviousSecond,
        ..StewartConfig::default()
    })
    .geometry;
    let near = nearest.condition_number(&s.home, 0.14);
    println!("Jacobian condition at home: V legs {v:.2}, near-radial {near:.1}");
    assert!(v < 7.0, "V layout condition {v}");
    assert!(near > 50.0, "near-radial layout condition {near}");
}

#[test]
fn legs_of_a_pair_converge_on_the_facing_pair_and_are_numbered_counter_clockwise() {
    let g = stewart().geometry;
    let az = |p: &nalgebra::Point3<f64>| p.y.atan2(p.x).to_degrees().rem_euclid(360.0);
    let base: Vec<f64> = g.base.iter().map(az).collect();
    let platform: Vec<f64> = g.platform.iter().map(az).collect();
    let expect_base = [316.5, 43.5, 76.5, 163.5, 196.5, 283.5];
    let expect_platform = [344.5, 15.5, 104.5, 135.5, 224.5, 255.5];
    for i in 0..6 {
        assert!(
            (base[i] - expect_base[i]).abs() < 1e-9,
            "base {i}: {}",
            base[i]
        );
        assert!(
            (platform[i] - expect_platform[i]).abs() < 1e-9,
            "platform {i}: {}",
            platform[i]
        );
    }
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    let s = stewart();
    let poses = [
        s.home,
        pose_near_home(
            &s,
            Vector3::new(0.03, -0.02, 0.04),
            Vector3::new(0.02, -0.01, 0.03),
        ),
        pose_near_home(
            &s,
            Vector3::new(-0.05, 0.04, -0.03),
            Vector3::new(-0.03, 0.02, -0.02),
        ),
    ];
    let eps = 1e-6;
    for pose in &poses {
        let (_, j) = s.geometry.inverse_with_jacobian(pose);
        for k in 0..6 {
            // Perturb by a twist: translation in the base frame, rotation applied on the
            // left, matching the Jacobian's (v, ω) convention.
            let perturb = |sign: f64| {
                let mut d = Vector3::zeros();
                d[k % 3] = sign * eps;
                if k < 3 {
                    Pose::from_parts(
                        Translation3::from(pose.translation.vector + d),
                        pose.rotation,
                    )
                } else {
                    Pose::from_parts(
                        pose.translation,
                        UnitQuaternion::from_scaled_axis(d) * pose.rotation,
                    )
                }
            };
            let plus = s.geometry.inverse(&perturb(1.0));
            let minus = s.geometry.inverse(&perturb(-1.0));
            let column = (plus - minus) / (2.0 * eps);
            let err = (column - j.column(k)).amax();
            assert!(err < 1e-8, "column {k}: finite-difference mismatch {err:e}");
        }
    }
}

#[test]
fn forward_kinematics_converges_in_few_iterations_warm_and_cold() {
    let s = stewart();
    let target = pose_near_home(
        &s,
        Vector3::new(0.05, 0.03, -0.04),
        Vector3::new(0.03, 0.02, -0.04),
    );
    let legs = s.geometry.inverse(&target);
    let cold = s.forward(&legs, &s.home).unwrap();
    let (dp, dr) = pose_distance(&cold.pose, &target);
    assert!(dp < 1e-9 && dr < 1e-9, "cold: {dp:e} m, {dr:e} rad");
    assert!(cold.iterations <= 5, "cold iterations {}", cold.iterations);
    // Warm: start from where the platform was one 1 kHz tick earlier at 0.3 m/s.
    let previous = pose_near_home(
        &s,
        Vector3::new(0.0497, 0.03, -0.04),
        Vector3::new(0.03, 0.02, -0.04),
    );
    let warm = s.forward(&legs, &previous).unwrap();
    assert!(warm.iterations <= 3, "warm iterations {}", warm.iterations);
    let (dp, dr) = pose_distance(&warm.pose, &target);
    assert!(dp < 1e-9 && dr < 1e-9, "warm: {dp:e} m, {dr:e} rad");
}

#[test]
fn forward_kinematics_refuses_a_pose_outside_the_task_space() {
    let s = stewart();
    let outside = pose_near_home(&s, Vector3::new(0.0, 0.0, 0.09), Vector3::zeros());
    let legs = s.geometry.inverse(&outside);
    match s.forward(&legs, &s.home) {
        Err(StewartError::OutsideWorkspace { distance_m }) => {
            assert!((distance_m - 0.09).abs() < 1e-9)
        }
        other => panic!("expected OutsideWorkspace, got {other:?}"),
    }
    assert!(matches!(
        s.legs_for(&outside),
        Err(StewartError::OutsideWorkspace { .. })
    ));
}

#[test]
fn leg_lengths_outside_the_stroke_are_refused_before_solving() {
    let s = stewart();
    let mut legs = s.geometry.inverse(&s.home);
    legs[3] = s.max_length_m + 1e-4;
    assert!(matches!(
        s.forward(&legs, &s.home),
        Err(StewartError::Stroke { leg: 4, .. })
    ));
    legs[3] = f64::NAN;
    assert!(matches!(
        s.forward(&legs, &s.home),
        Err(StewartError::Stroke { leg: 4, .. })
    ));
}

#[test]
fn non_convergence_and_singularity_are_reported_not_hidden() {
    let s = stewart();
    let target = pose_near_home(&s, Vector3::new(0.05, 0.0, 0.0), Vector3::zeros());
    let legs = s.geometry.inverse(&target);
    let one_step = NewtonSettings {
        max_iterations: 1,
        ..NewtonSettings::default()
    };
    assert!(matches!(
        s.geometry.forward(&legs, &s.home, &one_step),
        Err(KinematicsError::NotConverged { iterations: 1, .. })
    ));
    // With the platform in the base plane every leg is horizontal: no leg can resist a
    // vertical motion, so the Jacobian's z column vanishes.
    let flat = Pose::identity();
    let flat_legs = s.geometry.inverse(&flat).add_scalar(1e-3);
    assert!(matches!(
        s.geometry
            .forward(&flat_legs, &flat, &NewtonSettings::default()),
        Err(KinematicsError::Singular { .. })
    ));
    let mut bad = legs;
    bad[0] = f64::INFINITY;
    assert_eq!(
        s.geometry
            .forward(&bad, &s.home, &NewtonSettings::default()),
        Err(KinematicsError::NonFinite)
    );
}

#[test]
fn general_geometry_round_trips_too() {
    // A skewed, asymmetric 6-6 manipulator: nothing in the solver relies on symmetry.
    let g = HexapodGeometry {
        base: [
            [1.0, 0.1, 0.0],
            [0.4, 0.9, 0.05],
            [-0.6, 0.8, 0.0],
            [-1.1, -0.2, -0.05],
            [-0.3, -0.95, 0.0],
            [0.6, -0.7, 0.02],
        ]
        .map(nalgebra::Point3::from),
        platform: [
            [0.3, 0.25, 0.0],
            [-0.1, 0.4, 0.0],
            [-0.35, 0.1, 0.01],
            [-0.25, -0.3, 0.0],
            [0.1, -0.38, -0.01],
            [0.38, -0.1, 0.0],
        ]
        .map(nalgebra::Point3::from),
    };
    let target = Pose::from_parts(
        Translation3::new(0.05, -0.03, 1.2),
        UnitQuaternion::from_euler_angles(0.1, -0.05, 0.3),
    );
    let start = Pose::translation(0.0, 0.0, 1.0);
    let sol = g
        .forward(&g.inverse(&target), &start, &NewtonSettings::default())
        .unwrap();
    let (dp, dr) = pose_distance(&sol.pose, &target);
    assert!(dp < 1e-9 && dr < 1e-9, "{dp:e} m, {dr:e} rad");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn ik_then_fk_is_the_identity_in_the_task_space(
        r in 0.0f64..0.075, theta in 0.0f64..std::f64::consts::PI, phi in 0.0f64..std::f64::consts::TAU,
        ax in -1.0f64..1.0, ay in -1.0f64..1.0, az in -1.0f64..1.0, angle_deg in 0.0f64..4.0,
    ) {
        let s = stewart();
        let offset = Vector3::new(r * theta.sin() * phi.cos(), r * theta.sin() * phi.sin(), r * theta.cos());
        let axis = Vector3::new(ax, ay, az);
        prop_assume!(axis.norm() > 1e-3);
        let target = pose_near_home(&s, offset, axis.normalize() * angle_deg.to_radians());
        let legs = s.legs_for(&target).expect("poses this close to home are within the stroke");
        let sol = s.forward(&legs, &s.home).unwrap();
        let (dp, dr) = pose_distance(&sol.pose, &target);
        prop_assert!(dp < 1e-9, "position error {dp:e} m");
        prop_assert!(dr < 1e-9, "rotation error {dr:e} rad");
        prop_assert!(sol.iterations <= 6, "iterations {}", sol.iterations);
    }
}

#[test]
fn the_papers_printed_step_sign_walks_away_from_the_solution() {
    // Paper §4, Step 3 prints S = −J⁻¹·ΔL with ΔL = L_desired − L(P); Newton's step is
    // +J⁻¹·ΔL. Run both from home towards the same pose and compare.
    let s = stewart();
    let target = pose_near_home(
        &s,
        Vector3::new(0.02, 0.01, -0.015),
        Vector3::new(0.01, 0.0, 0.005),
    );
    let legs = s.geometry.inverse(&target);
    let run = |sign: f64| {
        let mut pose = s.home;
        for _ in 0..5 {
            let (current, j) = s.geometry.inverse_with_jacobian(&pose);
            let step = j.lu().solve(&(legs - current)).unwrap() * sign;
            pose.translation.vector += step.fixed_rows::<3>(0);
            pose.rotation =
                UnitQuaternion::from_scaled_axis(Vector3::from(step.fixed_rows::<3>(3)))
                    * pose.rotation;
        }
        (s.geometry.inverse(&pose) - legs).amax()
    };
    let newton = run(1.0);
    let printed = run(-1.0);
    println!(
        "worst leg residual after 5 steps: Newton {newton:.1e} m, paper's printed sign {printed:.1e} m"
    );
    assert!(newton < 1e-12);
    assert!(printed > 0.01, "the printed sign diverges: {printed}");
}
