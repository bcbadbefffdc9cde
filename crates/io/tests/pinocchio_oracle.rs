//! External oracle: Pinocchio 4.1.0 outputs committed as JSON fixtures by
//! `scripts/pinocchio_fixtures.py`, compared entry by entry at 1e-9 relative (the largest
//! error of each case is printed: `--nocapture`).
#![allow(clippy::needless_range_loop)]

use common::{repo, vec1};
use nalgebra::DMatrix;
use sacm_core::dynamics::kinematics::point_jacobian;
use sacm_core::dynamics::*;
use sacm_core::model::builtin::{thesis_arm, SET_4_79, SET_4_81, SET_5_40};
use sacm_core::Model;
use sacm_io::urdf::{load_urdf_file, UrdfOptions};
use serde_json::Value;

mod common;

fn mat(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vec1).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

thread_local! {
    /// The largest error seen by [`close`] on this thread since [`take_worst`]: relative to
    /// the tolerance's scale (the larger of 1 and the fixture's largest entry), with the
    /// quantity it was found in.
    static WORST: std::cell::RefCell<(f64, String)> = const { std::cell::RefCell::new((0.0, String::new())) };
}

fn close(what: &str, case: &str, k: usize, ours: &[f64], theirs: &[f64]) {
    common::close_to("Pinocchio", what, case, k, ours, theirs);
    let scale = theirs.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    let err = ours
        .iter()
        .zip(theirs)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs() / scale));
    WORST.with(|w| {
        let mut w = w.borrow_mut();
        if err > w.0 {
            *w = (err, format!("{what}, state {k}"));
        }
    });
}

fn take_worst() -> (f64, String) {
    WORST.with(|w| std::mem::take(&mut *w.borrow_mut()))
}

fn model_for(case: &str, fixture: &Value) -> Model {
    let mut model = rigid_model_for(case, fixture);
    // Pinocchio's armature: into M's diagonal, rnea, aba and the kinetic energy.
    for (i, a) in vec1(&fixture["armature"]).into_iter().enumerate() {
        model.set_armature(i, a).unwrap();
    }
    model
}

fn rigid_model_for(case: &str, fixture: &Value) -> Model {
    match case {
        "thesis_arm_4_79" => thesis_arm(case, &SET_4_79).unwrap(),
        "thesis_arm_4_81" => thesis_arm(case, &SET_4_81).unwrap(),
        "thesis_arm_5_40" => thesis_arm(case, &SET_5_40).unwrap(),
        _ => {
            let locks = fixture["locked"]
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| (k.clone(), v.as_f64().unwrap()))
                .collect();
            let src = fixture["source"].as_str().unwrap();
            load_urdf_file(
                &repo(src),
                &UrdfOptions {
                    locks,
                    ..Default::default()
                },
            )
            .unwrap()
        }
    }
}

/// Checks the case twice: with the generated kernels of the model's structure, which must be
/// `kernel` (the default), and with the generic recursions.
fn check_case(case: &str, kernel: Option<&str>) {
    let text = std::fs::read_to_string(repo(&format!("fixtures/pinocchio/{case}.json"))).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(model_for(case, &fx).generated_kernel(), kernel, "{case}");
    for generated in [true, false] {
        take_worst();
        check_case_with(case, generated);
        let (err, at) = take_worst();
        eprintln!("{case} (generated kernels {generated}): largest scaled error {err:.2e} ({at})");
    }
}

/// `generated`: let `aba` and `rnea` run the model structure's generated kernels, if any.
fn check_case_with(case: &str, generated: bool) {
    let text = std::fs::read_to_string(repo(&format!("fixtures/pinocchio/{case}.json"))).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    let mut model = model_for(case, &fx);
    model.set_generated_kernels(generated);
    let n = model.dof();
    let names: Vec<String> = fx["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    assert_eq!(model.joint_names(), names, "{case}: joint order");
    let pi_pin: Vec<f64> = fx["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(vec1)
        .collect();
    close("parameters", case, 0, &model.parameters(), &pi_pin);
    let mut ws = Workspace::new(&model);
    let states = fx["states"].as_array().unwrap();
    assert!(states.len() >= 10);
    let (mut m, mut c, mut y, mut jac) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, 10 * n),
        DMatrix::zeros(6, n),
    );
    let (mut hk, mut hp) = (vec![0.0; 10 * n], vec![0.0; 10 * n]);
    for (k, s) in states.iter().enumerate() {
        let (q, qd, qdd, tau_in) = (
            vec1(&s["q"]),
            vec1(&s["qd"]),
            vec1(&s["qdd"]),
            vec1(&s["tau_in"]),
        );
        let mut out = vec![0.0; n];
        rnea(&model, &mut ws.rnea, &q, &qd, &qdd, &mut out).unwrap();
        close("tau", case, k, &out, &vec1(&s["tau"]));
        gravity_torque(&model, &mut ws.rnea, &q, &mut out).unwrap();
        close("gravity", case, k, &out, &vec1(&s["gravity"]));
        nonlinear_effects(&model, &mut ws.rnea, &q, &qd, &mut out).unwrap();
        close(
            "nonlinear_effects",
            case,
            k,
            &out,
            &vec1(&s["nonlinear_effects"]),
        );
        aba(&model, &mut ws.aba, &q, &qd, &tau_in, &mut out).unwrap();
        close("qdd_forward", case, k, &out, &vec1(&s["qdd_forward"]));
        crba(&model, &mut ws.crba, &q, &mut m).unwrap();
        close(
            "mass_matrix",
            case,
            k,
            m.transpose().as_slice(),
            mat(&s["mass_matrix"]).transpose().as_slice(),
        );
        coriolis_matrix(&model, &mut ws.coriolis, &q, &qd, &mut c).unwrap();
        close(
            "coriolis_matrix",
            case,
            k,
            c.transpose().as_slice(),
            mat(&s["coriolis_matrix"]).transpose().as_slice(),
        );
        joint_torque_regressor(&model, &mut ws.regressor, &q, &qd, &qdd, &mut y).unwrap();
        close(
            "regressor",
            case,
            k,
            y.transpose().as_slice(),
            mat(&s["regressor"]).transpose().as_slice(),
        );
        let ke = kinetic_energy(&model, &mut ws.rnea, &q, &qd).unwrap();
        let pe = potential_energy(&model, &mut ws.kinematics, &q).unwrap();
        close(
            "kinetic_energy",
            case,
            k,
            &[ke],
            &[s["kinetic_energy"].as_f64().unwrap()],
        );
        close(
            "potential_energy",
            case,
            k,
            &[pe],
            &[s["potential_energy"].as_f64().unwrap()],
        );
        energy_regressor(
            &model,
            &mut ws.kinematics,
            &mut ws.rnea,
            &q,
            &qd,
            &mut hk,
            &mut hp,
        )
        .unwrap();
        close(
            "kinetic_energy_regressor",
            case,
            k,
            &hk,
            &vec1(&s["kinetic_energy_regressor"]),
        );
        close(
            "potential_energy_regressor",
            case,
            k,
            &hp,
            &vec1(&s["potential_energy_regressor"]),
        );
        forward_kinematics(&model, &mut ws.kinematics, &q).unwrap();
        let pos: Vec<f64> = (0..n)
            .flat_map(|i| ws.kinematics.o[i].trans.iter().copied().collect::<Vec<_>>())
            .collect();
        let pos_pin: Vec<f64> = s["joint_positions"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(vec1)
            .collect();
        close("joint_positions", case, k, &pos, &pos_pin);
        let rot: Vec<f64> = (0..n)
            .flat_map(|i| ws.kinematics.o[i].rot.transpose().as_slice().to_vec())
            .collect();
        let rot_pin: Vec<f64> = s["joint_rotations"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .flat_map(vec1)
                    .collect::<Vec<_>>()
            })
            .collect();
        close("joint_rotations", case, k, &rot, &rot_pin);
        let last = n - 1;
        let p = ws.kinematics.o[last].trans;
        point_jacobian(&model, &ws.kinematics, last, &p, &mut jac).unwrap();
        close(
            "jacobian_last",
            case,
            k,
            jac.transpose().as_slice(),
            mat(&s["jacobian_last"]).transpose().as_slice(),
        );
    }
}

#[test]
fn thesis_arm_sets_match_pinocchio() {
    for case in ["thesis_arm_4_79", "thesis_arm_4_81", "thesis_arm_5_40"] {
        check_case(case, Some("thesis_arm"));
    }
}

#[test]
fn panda_with_fingers_matches_pinocchio() {
    // Prismatic finger joints: no generated kernel.
    check_case("panda", None);
}

#[test]
fn panda_with_locked_fingers_matches_pinocchio() {
    check_case("panda_locked", Some("panda_arm"));
}

#[test]
fn ur5_matches_pinocchio() {
    check_case("ur5", Some("ur5"));
}

#[test]
fn ur5_with_motor_armature_matches_pinocchio() {
    check_case("ur5_armature", Some("ur5"));
}

#[test]
fn ur10_matches_pinocchio() {
    // The UR5's structure with the UR10's lengths and masses: the same generated kernel.
    check_case("ur10", Some("ur5"));
}

#[test]
fn xarm7_matches_pinocchio() {
    check_case("xarm7", None);
}

#[test]
fn z1_with_gripper_matches_pinocchio() {
    // The revolute gripper joint as a seventh degree of freedom.
    check_case("z1", None);
}

#[test]
fn z1_with_locked_gripper_matches_pinocchio() {
    check_case("z1_locked", None);
}

#[test]
fn kinova_j2s6s200_matches_pinocchio() {
    // Joints 1, 4 and 6 continuous (cos/sin pairs in Pinocchio's q).
    check_case("kinova_j2s6s200", None);
}
