//! The comparison of Stewart layouts in `docs/CONTROL.md`: every pairing the paper's text
//! allows ([`Pairing::ALL`]) on the field model's circles, measured over the task space
//! ([`Stewart::task_space_samples`]): the smallest gap between two actuator bodies, the
//! largest joint angles, the worst Jacobian condition number (rotations scaled by the
//! platform radius), the weakest stiffness and the stroke used.
//!
//! Stiffness: with every leg of axial stiffness k, the platform's compliance is
//! C = (JᵀJ)⁻¹/k. Under a pure force (the platform free to turn) the weakest
//! translational stiffness is k / λ_max(C_tt) and under a pure moment the weakest
//! rotational one k / λ_max(C_rr); both are printed per unit k (N/m per N/m, and
//! N·m/rad per N/m = m²).
//!
//! `cargo run --release -p feedtrack-control --example stewart_layouts`

use feedtrack_control::Pose;
use feedtrack_control::hexapod::Pairing;
use feedtrack_control::stewart::{Stewart, StewartConfig};
use nalgebra::Matrix3;

/// The worst figures of one layout over the task space.
struct Figures {
    home_length_m: f64,
    home_gap_m: f64,
    min_gap_m: f64,
    max_universal_deg: f64,
    max_spherical_deg: f64,
    max_condition: f64,
    min_translational: f64,
    min_rotational_m2: f64,
    max_stroke_used: f64,
}

fn measure(stewart: &Stewart, scale_m: f64) -> Figures {
    let mut f = Figures {
        home_length_m: stewart.home_length_m,
        home_gap_m: stewart.margins(&stewart.home).gap_m,
        min_gap_m: f64::INFINITY,
        max_universal_deg: 0.0,
        max_spherical_deg: 0.0,
        max_condition: 0.0,
        min_translational: f64::INFINITY,
        min_rotational_m2: f64::INFINITY,
        max_stroke_used: 0.0,
    };
    let half_stroke = (stewart.max_length_m - stewart.min_length_m) / 2.0;
    for pose in stewart.task_space_samples() {
        let m = stewart.margins(&pose);
        f.min_gap_m = f.min_gap_m.min(m.gap_m);
        f.max_universal_deg = f.max_universal_deg.max(m.universal.1.to_degrees());
        f.max_spherical_deg = f.max_spherical_deg.max(m.spherical.1.to_degrees());
        f.max_condition = f
            .max_condition
            .max(stewart.geometry.condition_number(&pose, scale_m));
        let (translational, rotational) = weakest_stiffness(stewart, &pose);
        f.min_translational = f.min_translational.min(translational);
        f.min_rotational_m2 = f.min_rotational_m2.min(rotational);
        let legs = stewart.geometry.inverse(&pose);
        let used = legs.add_scalar(-stewart.home_length_m).amax() / half_stroke;
        f.max_stroke_used = f.max_stroke_used.max(used);
    }
    f
}

/// The weakest translational (N/m) and rotational (N·m/rad) stiffness at `pose`, per unit
/// of leg stiffness (N/m); zero where the Jacobian is singular.
fn weakest_stiffness(stewart: &Stewart, pose: &Pose) -> (f64, f64) {
    let (_, j) = stewart.geometry.inverse_with_jacobian(pose);
    let Some(compliance) = (j.transpose() * j).try_inverse() else {
        return (0.0, 0.0);
    };
    let largest = |block: Matrix3<f64>| block.symmetric_eigenvalues().max();
    let c_tt: Matrix3<f64> = compliance.fixed_view::<3, 3>(0, 0).into();
    let c_rr: Matrix3<f64> = compliance.fixed_view::<3, 3>(3, 3).into();
    (1.0 / largest(c_tt), 1.0 / largest(c_rr))
}

fn main() {
    let base = StewartConfig::default();
    println!(
        "task space: {:.0} mm sphere, {:.1} deg tilt; body {:.0} mm, clearance {:.0} mm",
        base.workspace_radius_m * 1e3,
        base.task_tilt_rad.to_degrees(),
        base.leg_diameter_m * 1e3,
        base.min_clearance_m * 1e3
    );
    println!(
        "| pairing | home leg (m) | gap at home (mm) | smallest gap (mm) | universal max (deg) | spherical max (deg) | condition max | weakest k_t (per k) | weakest k_r (m²) | stroke used |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for pairing in Pairing::ALL {
        let stewart = Stewart::new(&StewartConfig { pairing, ..base });
        let f = measure(&stewart, base.platform_radius_m);
        let buildable = if stewart.check_task_space().is_ok() {
            ""
        } else {
            " ✗"
        };
        println!(
            "| `{}`{buildable} | {:.4} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.3} | {:.4} | {:.0} % |",
            pairing.name(),
            f.home_length_m,
            f.home_gap_m * 1e3,
            f.min_gap_m * 1e3,
            f.max_universal_deg,
            f.max_spherical_deg,
            f.max_condition,
            f.min_translational,
            f.min_rotational_m2,
            f.max_stroke_used * 100.0
        );
    }
}
