//! External oracle for the built-in DH models: the Robotics Toolbox for Python's own
//! `Puma560()` (roboticstoolbox-python 1.5.0), its outputs committed as JSON fixtures by
//! `scripts/rtb_fixtures.py`, compared entry by entry at 1e-9 relative. The Toolbox model is
//! independent of ours (its parameters are not copied from sacm), so a wrong mass, centre of
//! mass, inertia, armature or friction coefficient in `puma560`, `puma560-rigid` or
//! models/dh/puma560.toml fails here.
#![allow(clippy::needless_range_loop)]

use common::{repo, vec1};
use nalgebra::DMatrix;
use sacm_core::dynamics::*;
use sacm_core::model::builtin::builtin;
use sacm_core::Model;
use sacm_io::load_model;
use serde_json::Value;

mod common;

fn close(what: &str, case: &str, k: usize, ours: &[f64], theirs: &[f64]) {
    common::close_to("Toolbox", what, case, k, ours, theirs)
}

fn fixture(case: &str) -> Value {
    let text = std::fs::read_to_string(repo(&format!("fixtures/rtb/{case}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The Toolbox's friction torque made comparable with ours. The Toolbox adds
/// `-|G| (B |G| qd + Tc)` to the motor torque, with `Tc = Tc+` for `qd > 0` and `Tc-` for
/// `qd < 0` (asymmetric Coulomb friction); sacm's `f(qd)` (subtracted from the torque) is
/// `B G^2 qd + mean(|Tc+|, |Tc-|) |G| sign(qd)`. So `f = -friction_rtb + |G| (sign(qd)
/// mean - Tc)`: the second term is the documented difference, zero for the viscous part.
fn expected_friction(fx: &Value, qd: &[f64], rtb: &[f64]) -> Vec<f64> {
    let g = vec1(&fx["joints"]["G"]);
    let tc: Vec<Vec<f64>> = fx["joints"]["Tc"]
        .as_array()
        .unwrap()
        .iter()
        .map(vec1)
        .collect();
    (0..qd.len())
        .map(|i| {
            let mean = 0.5 * (tc[i][0].abs() + tc[i][1].abs());
            let (s, tc_i) = if qd[i] > 0.0 {
                (1.0, tc[i][0])
            } else if qd[i] < 0.0 {
                (-1.0, tc[i][1])
            } else {
                (0.0, 0.0)
            };
            -rtb[i] + g[i].abs() * (s * mean - tc_i)
        })
        .collect()
}

fn check(case: &str, mut model: Model, generated: bool) {
    let fx = fixture(case);
    model.set_generated_kernels(generated);
    let n = model.dof();
    let mut ws = Workspace::new(&model);
    let states = fx["states"].as_array().unwrap();
    assert!(states.len() >= 20, "{case}: {} states", states.len());
    let mut m = DMatrix::zeros(n, n);
    let (mut out, mut qdd_fd) = (vec![0.0; n], vec![0.0; n]);
    for (k, s) in states.iter().enumerate() {
        let (q, qd, qdd, tau) = (
            vec1(&s["q"]),
            vec1(&s["qd"]),
            vec1(&s["qdd"]),
            vec1(&s["tau"]),
        );
        rnea(&model, &mut ws.rnea, &q, &qd, &qdd, &mut out).unwrap();
        close("tau", case, k, &out, &tau);
        gravity_torque(&model, &mut ws.rnea, &q, &mut out).unwrap();
        close("gravity", case, k, &out, &vec1(&s["gravity"]));
        crba(&model, &mut ws.crba, &q, &mut m).unwrap();
        let rows: Vec<Vec<f64>> = s["mass_matrix"]
            .as_array()
            .unwrap()
            .iter()
            .map(vec1)
            .collect();
        for i in 0..n {
            let ours: Vec<f64> = (0..n).map(|j| m[(i, j)]).collect();
            close(&format!("mass_matrix row {i}"), case, k, &ours, &rows[i]);
        }
        // Forward dynamics of the Toolbox's torque gives back its acceleration.
        aba(&model, &mut ws.aba, &q, &qd, &tau, &mut qdd_fd).unwrap();
        close("aba(tau)", case, k, &qdd_fd, &qdd);
        model.friction_torque(&qd, &mut out);
        let want = expected_friction(&fx, &qd, &vec1(&s["friction"]));
        close("friction", case, k, &out, &want);
    }
}

#[test]
fn builtin_puma560_equals_the_robotics_toolbox() {
    check("puma560", builtin("puma560").unwrap(), true);
    check("puma560", builtin("puma560").unwrap(), false);
}

#[test]
fn builtin_puma560_rigid_equals_the_robotics_toolbox_without_armature() {
    check("puma560_rigid", builtin("puma560-rigid").unwrap(), true);
    check("puma560_rigid", builtin("puma560-rigid").unwrap(), false);
}

#[test]
fn puma560_dh_file_equals_the_robotics_toolbox() {
    let model = load_model(&repo("models/dh/puma560.toml"), &[]).unwrap();
    check("puma560", model, true);
}

/// Guards the masses of links 4 and 5 (0.82 and 0.34 kg in Corke & Armstrong-Helouvry 1994;
/// they were once shifted by one link): the fixture's masses are the Toolbox's, not ours.
#[test]
fn puma560_link_masses_are_the_toolbox_masses() {
    let fx = fixture("puma560");
    let want = vec1(&fx["joints"]["m"]);
    let model = builtin("puma560").unwrap();
    let ours: Vec<f64> = (0..model.dof())
        .map(|i| model.parameters()[10 * i])
        .collect();
    assert_eq!(ours, want);
}
