//! The implicit plant step on the light-wrist Panda of `fixtures/mujoco/` (wrist axial inertia
//! 9.4e-5 kg m^2, damping 0.5 N m s/rad: `h lambda ~ 5` at 1 kHz, beyond RK4's 2.785):
//! stable where RK4 diverges, stuck joints exactly at rest, friction only dissipating.

mod common;

use common::repo;
use sacm_core::dynamics::energy::{kinetic_energy, potential_energy};
use sacm_core::dynamics::kinematics::KinematicsWs;
use sacm_core::dynamics::rnea::{gravity_torque, RneaWs};
use sacm_core::model::Model;
use sacm_core::sim::implicit::ImplicitEuler;
use sacm_core::sim::{Divergence, RunOutput, StopReason};
use sacm_io::resolve::resolve;
use sacm_io::scenario::parse_scenario;

const ARMATURE: [f64; 7] = [0.1, 0.1, 0.05, 0.05, 0.01, 0.0, 0.0];
const Q0: [f64; 7] = [0.0, std::f64::consts::PI, 0.0, 0.0, 0.0, 0.0, 0.0];

fn arm() -> Model {
    let path = repo("fixtures/mujoco/light_wrist_panda.urdf");
    let mut m = sacm_io::urdf::load_urdf_file(&path, &Default::default()).unwrap();
    for (i, a) in ARMATURE.iter().enumerate() {
        m.set_armature(i, *a).unwrap();
    }
    m
}

fn run(text: &str, sets: &[String]) -> RunOutput {
    let s = parse_scenario(text, "test", sets).unwrap();
    resolve(&s).unwrap().simulation.run(&mut |_| {})
}

fn fixture_run(integrator: &str, sets: &[&str]) -> RunOutput {
    let text = std::fs::read_to_string(repo("fixtures/mujoco/open_loop.toml")).unwrap();
    let mut all = vec![
        format!(
            "model.name=\"{}\"",
            repo("fixtures/mujoco/light_wrist_panda.urdf")
        ),
        format!("controller.file=\"{}\"", repo("fixtures/mujoco/tau.csv")),
        format!("rates.integrator=\"{integrator}\""),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    run(&text, &all)
}

fn column(out: &RunOutput, name: &str) -> Vec<f64> {
    out.tape.column(name).unwrap().to_vec()
}

#[test]
fn the_stiff_wrist_is_stable_with_the_implicit_step_and_diverges_with_rk4() {
    // The implicit step reaches the horizon (its accuracy: tests/mujoco_oracle.rs).
    let out = fixture_run("implicit", &[]);
    assert!(out.stop.is_horizon(), "{}", out.stop.describe());
    for sets in [
        vec![],
        // The damping alone diverges RK4: h lambda ~ 5 > 2.785.
        vec!["plant.coulomb=[0, 0, 0, 0, 0, 0, 0]"],
    ] {
        let out = fixture_run("rk4", &sets);
        match &out.stop {
            StopReason::Diverged { t, why } => {
                assert!(*t <= 0.05, "{sets:?}: diverged only at {t} s");
                assert!(
                    matches!(
                        why,
                        Divergence::VelocityBound { .. } | Divergence::NonFinite { .. }
                    ),
                    "{why}"
                );
            }
            other => panic!("{sets:?}: RK4 should diverge, stopped by {other:?}"),
        }
    }
}

/// Joints 1-6 held by exact gravity compensation at the hanging pose (no net torque), the
/// wrist driven at `2 Fc` for 0.2 s, then at `Fc / 2`, below its friction, for 0.3 s.
fn hold_scenario() -> String {
    let arm = arm();
    let mut g = [0.0; 7];
    gravity_torque(&arm, &mut RneaWs::new(&arm), &Q0, &mut g).unwrap();
    let fc = arm.joints()[6].friction.coulomb;
    let row = |extra: f64| {
        let mut r = g;
        r[6] += extra;
        format!("{r:?}")
    };
    format!(
        r#"name = "hold"
duration = 0.5
[model]
name = "{}"
armature = {ARMATURE:?}
[controller]
kind = "open-loop"
t = [0.0, 0.2]
tau = [{}, {}]
[trajectory]
kind = "setpoint"
q = {Q0:?}
"#,
        repo("fixtures/mujoco/light_wrist_panda.urdf"),
        row(2.0 * fc),
        row(0.5 * fc)
    )
}

#[test]
fn a_stuck_joint_stays_exactly_at_rest_where_rk4_chatters() {
    let text = hold_scenario();
    let out = run(&text, &["rates.integrator=\"implicit\"".into()]);
    assert!(out.stop.is_horizon(), "{}", out.stop.describe());
    let drop = 200; // t = 0.2 s at 1 kHz
    for i in 1..=6 {
        let qd = column(&out, &format!("qd{i}"));
        assert!(
            qd.iter().all(|v| *v == 0.0),
            "joint {i} moved: {:?}",
            qd.iter().find(|v| **v != 0.0)
        );
    }
    let (q7, qd7) = (column(&out, "q7"), column(&out, "qd7"));
    assert!(
        qd7[1..drop].iter().all(|v| *v > 0.0),
        "the wrist slides while driven at 2 Fc"
    );
    // Stopped within a step of the drop and exactly at rest to the end: no chatter.
    assert!(
        qd7[drop + 1..].iter().all(|v| *v == 0.0),
        "{:?}",
        &qd7[drop..drop + 5]
    );
    assert!(q7[drop + 1..].iter().all(|v| *v == q7[drop + 1]));

    // The explicit treatment of the same friction (the wrist's damping a tenth, so that
    // RK4 is stable: h lambda ~ 0.5): the held wrist oscillates about zero speed.
    let out = run(
        &text,
        &[
            "rates.integrator=\"rk4\"".into(),
            "plant.viscous=[1.0, 1.0, 0.8, 0.8, 0.5, 0.5, 0.05]".into(),
        ],
    );
    assert!(out.stop.is_horizon(), "{}", out.stop.describe());
    let qd7 = column(&out, "qd7");
    let flips = qd7[drop + 1..]
        .windows(2)
        .filter(|w| w[0] * w[1] < 0.0)
        .count();
    let peak = qd7[drop + 1..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    println!("rk4 + explicit Coulomb: {flips} sign changes of qd7 in 0.3 s, peak {peak:.3} rad/s");
    // Not at rest: an oscillation (more than one overshoot of zero), of the order of one
    // step's friction impulse h Fc / M_77 ~ 1 rad/s.
    assert!(flips > 1 && peak > 0.0, "{flips} sign changes, peak {peak}");
}

/// Total mechanical energy (kinetic with the rotors', potential) of the arm at `x = [q; qd]`.
fn energy(arm: &Model, rnea: &mut RneaWs, kin: &mut KinematicsWs, x: &[f64]) -> f64 {
    let (q, qd) = x.split_at(7);
    kinetic_energy(arm, rnea, q, qd).unwrap() + potential_energy(arm, kin, q).unwrap()
}

#[test]
fn friction_and_damping_never_inject_energy() {
    let arm = arm();
    let (mut rnea, mut kin) = (RneaWs::new(&arm), KinematicsWs::new(&arm));
    let mut step = ImplicitEuler::new(&arm);
    let mut x = [0.0; 14];
    x[..7].copy_from_slice(&Q0);
    x[7..].copy_from_slice(&[0.5, -0.5, 0.8, -0.8, 1.5, -2.0, 3.0]);
    let tau = [0.0; 7];
    let h = 1e-3;
    let mut e = energy(&arm, &mut rnea, &mut kin, &x);
    let e0 = e;
    for k in 0..3000 {
        step.step(&arm, &tau, &mut x, h).unwrap();
        let r = step.report();
        assert!(
            r.friction_work <= 0.0 && r.damping_work <= 0.0,
            "step {k}: {r:?}"
        );
        assert!(r.solve.exact, "step {k}: {r:?}");
        let next = energy(&arm, &mut rnea, &mut kin, &x);
        assert!(next <= e, "step {k}: energy rose from {e} to {next} J");
        e = next;
    }
    // At rest and stuck (the hanging pose's residual gravity torques are below Fc).
    assert!(x[7..].iter().all(|v| *v == 0.0), "{:?}", &x[7..]);
    println!("energy {e0:.6} J -> {e:.6} J over 3 s with tau = 0");
}
