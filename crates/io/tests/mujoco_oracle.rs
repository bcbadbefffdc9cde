//! sacm's implicit plant step against MuJoCo (`fixtures/mujoco/`, written by
//! `scripts/mujoco_plant.py`): the light-wrist Panda with damping, Coulomb friction and
//! armature, driven open loop by the same torque sequence (docs/PLANT.md).
//!
//! `cargo test --release -p sacm-io --test mujoco_oracle -- --nocapture` prints the figures.

mod common;

use common::{repo, vec1, TOL};
use nalgebra::DMatrix;
use sacm_core::dynamics::aba::{aba, AbaWs};
use sacm_core::dynamics::crba::{crba, CrbaWs};
use sacm_core::sim::RunOutput;
use sacm_io::resolve::resolve;
use sacm_io::scenario::{parse_scenario, IntegratorChoice};

/// Header and rows of a fixture CSV (`#` lines skipped).
fn csv(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(repo(&format!("fixtures/mujoco/{name}"))).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn meta() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(repo("fixtures/mujoco/meta.json")).unwrap())
        .unwrap()
}

/// The committed scenario (`fixtures/mujoco/open_loop.toml`, paths from the repository
/// root) with absolute paths and `sets`.
fn run(sets: &[&str]) -> (RunOutput, sacm_io::resolve::Resolved) {
    let text = std::fs::read_to_string(repo("fixtures/mujoco/open_loop.toml")).unwrap();
    let mut all = vec![
        format!(
            "model.name=\"{}\"",
            repo("fixtures/mujoco/light_wrist_panda.urdf")
        ),
        format!("controller.file=\"{}\"", repo("fixtures/mujoco/tau.csv")),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let s = parse_scenario(&text, "open_loop.toml", &all).unwrap();
    let mut r = resolve(&s).unwrap();
    let out = r.simulation.run(&mut |_| {});
    (out, r)
}

fn column(out: &RunOutput, name: &str) -> Vec<f64> {
    out.tape.column(name).unwrap().to_vec()
}

#[test]
fn frictionless_the_step_is_mujocos_implicitfast_to_rounding() {
    let (out, r) = run(&["plant.coulomb=[0, 0, 0, 0, 0, 0, 0]"]);
    assert!(out.stop.is_horizon(), "{}", out.stop.describe());
    assert_eq!(r.scenario.rates.integrator, IntegratorChoice::Implicit);
    let (header, rows) = csv("trajectory_frictionless.csv");
    let every = meta()["record_every"].as_u64().unwrap() as usize;
    let mut worst = 0.0f64;
    for name in header.iter().skip(1) {
        let ours = column(&out, name);
        for (k, row) in rows.iter().enumerate() {
            let c = header.iter().position(|h| h == name).unwrap();
            let e = (ours[k * every] - row[c]).abs();
            worst = worst.max(e);
            assert!(
                e <= TOL,
                "{name} at t = {}: ours {} vs MuJoCo {}",
                row[0],
                ours[k * every],
                row[c]
            );
        }
    }
    println!("frictionless: max |error| over q, qd = {worst:.3e}");
}

/// The derived bound of `|q_sacm - q_mujoco|` per joint (docs/PLANT.md, "Against MuJoCo"):
/// the two first-order schemes' truncation, `h ∫|qdd| dt`, plus MuJoCo's friction-loss
/// constraint: its braking impulse is solved with `M` and then scaled by `(M + h D)^-1 M`, so
/// at each stick onset the joint runs on `h |qd^-| h D_i / M_ii` further, and its impedance
/// `d < 1` lets a stuck joint creep by `(1 - d) h^2 |a0_i|` a step (`a0` the acceleration
/// without friction).
fn derived_tolerance(out: &RunOutput, r: &sacm_io::resolve::Resolved) -> Vec<f64> {
    let m = meta();
    let h = m["timestep"].as_f64().unwrap();
    let d = vec1(&m["solimp_friction"])[0];
    let model = &r.simulation.plant.model;
    let n = model.dof();
    let q: Vec<Vec<f64>> = (1..=n).map(|i| column(out, &format!("q{i}"))).collect();
    let qd: Vec<Vec<f64>> = (1..=n).map(|i| column(out, &format!("qd{i}"))).collect();
    let tau: Vec<Vec<f64>> = (1..=n).map(|i| column(out, &format!("tau{i}"))).collect();
    let damping: Vec<f64> = model.joints().iter().map(|j| j.friction.viscous).collect();
    let (mut crba_ws, mut aba_ws) = (CrbaWs::new(model), AbaWs::new(model));
    let mut mass = DMatrix::zeros(n, n);
    let (mut qk, mut vk, mut input, mut a0) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut tol = vec![0.0; n];
    for k in 1..q[0].len() {
        for i in 0..n {
            qk[i] = q[i][k];
            vk[i] = qd[i][k];
            input[i] = tau[i][k] - damping[i] * vk[i];
            tol[i] += h * (qd[i][k] - qd[i][k - 1]).abs();
        }
        crba(model, &mut crba_ws, &qk, &mut mass).unwrap();
        aba(model, &mut aba_ws, &qk, &vk, &input, &mut a0).unwrap();
        for i in 0..n {
            if qd[i][k] == 0.0 {
                if qd[i][k - 1] != 0.0 {
                    tol[i] += h * qd[i][k - 1].abs() * h * damping[i] / mass[(i, i)];
                }
                tol[i] += (1.0 - d) * h * h * a0[i].abs();
            }
        }
    }
    tol
}

#[test]
fn damped_frictional_arm_follows_mujoco_within_the_derived_tolerance() {
    let (out, r) = run(&[]);
    assert!(out.stop.is_horizon(), "{}", out.stop.describe());
    // The default ("auto") takes the implicit step for this arm.
    assert_eq!(r.scenario.rates.integrator, IntegratorChoice::Implicit);
    let (header, rows) = csv("trajectory.csv");
    let every = meta()["record_every"].as_u64().unwrap() as usize;
    let tol = derived_tolerance(&out, &r);
    let n = tol.len();
    for i in 1..=n {
        let c = header.iter().position(|x| *x == format!("q{i}")).unwrap();
        let cv = header.iter().position(|x| *x == format!("qd{i}")).unwrap();
        let (q, qd) = (
            column(&out, &format!("q{i}")),
            column(&out, &format!("qd{i}")),
        );
        let (mut eq, mut ev, mut at) = (0.0f64, 0.0f64, 0.0);
        for (k, row) in rows.iter().enumerate() {
            let e = (q[k * every] - row[c]).abs();
            if e > eq {
                (eq, at) = (e, row[0]);
            }
            ev = ev.max((qd[k * every] - row[cv]).abs());
        }
        let stuck = qd.iter().filter(|v| **v == 0.0).count() as f64 / qd.len() as f64;
        println!(
            "joint {i}: max |q error| {eq:.3e} rad (t = {at:.3} s), tolerance {:.3e}; max |qd error| {ev:.3e} rad/s; stuck {:.0} % of steps",
            tol[i - 1],
            100.0 * stuck
        );
        assert!(
            eq <= tol[i - 1],
            "joint {i}: |q error| {eq:e} at t = {at} > tolerance {:e}",
            tol[i - 1]
        );
    }
}

#[test]
fn auto_takes_rk4_only_where_the_damping_and_friction_allow() {
    // Coulomb friction: implicit (checked above). Damping alone: the wrist's
    // h lambda = 1e-3 * 0.5 / 9.4e-5 ~ 5 >= 2: implicit.
    let (_, r) = run(&["plant.coulomb=[0, 0, 0, 0, 0, 0, 0]", "duration=0.01"]);
    assert_eq!(r.scenario.rates.integrator, IntegratorChoice::Implicit);
    // A hundredth of the damping: h lambda ~ 0.05: rk4, and it runs.
    let (out, r) = run(&[
        "plant.coulomb=[0, 0, 0, 0, 0, 0, 0]",
        "plant.viscous=[0.01, 0.01, 0.008, 0.008, 0.005, 0.005, 0.005]",
    ]);
    assert_eq!(r.scenario.rates.integrator, IntegratorChoice::Rk4);
    assert!(out.stop.is_horizon(), "{}", out.stop.describe());
    // A friction event adds Coulomb friction later in the run: implicit from the start.
    let (_, r) = run(&[
        "plant.coulomb=[0, 0, 0, 0, 0, 0, 0]",
        "plant.viscous=[0.01, 0.01, 0.008, 0.008, 0.005, 0.005, 0.005]",
        "event=[{ kind = \"friction\", t = 0.005, viscous = 0.01, coulomb = 0.1, joint = 7 }]",
        "duration=0.01",
    ]);
    assert_eq!(r.scenario.rates.integrator, IntegratorChoice::Implicit);
}

#[test]
fn open_loop_errors_name_the_file_and_the_field() {
    let text = std::fs::read_to_string(repo("fixtures/mujoco/open_loop.toml")).unwrap();
    let urdf = format!(
        "model.name=\"{}\"",
        repo("fixtures/mujoco/light_wrist_panda.urdf")
    );
    let resolve_err = |sets: &[String]| match parse_scenario(&text, "open_loop.toml", sets) {
        Err(e) => e.to_string(),
        Ok(s) => resolve(&s).err().expect("an error").to_string(),
    };
    let e = resolve_err(&[urdf.clone(), "controller.file=\"no/such.csv\"".into()]);
    assert!(
        e.starts_with("controller.file is 'no/such.csv', expected a readable CSV file"),
        "{e}"
    );
    let e = resolve_err(&[urdf.clone(), "controller.t=[0.0]".into()]);
    assert!(
        e.contains("controller.file is 'fixtures/mujoco/tau.csv' with controller.t and controller.tau also given"),
        "{e}"
    );
    // A sequence for 6 joints on a 7-joint arm.
    let dir = std::env::temp_dir().join(format!("sacm-open-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("six.csv");
    std::fs::write(&csv, "t,tau1,tau2,tau3,tau4,tau5,tau6\n0,1,2,3,4,5,6\n").unwrap();
    let e = resolve_err(&[urdf, format!("controller.file=\"{}\"", csv.display())]);
    assert!(
        e.starts_with("controller.tau[0] is 6 entries, expected 7 entries (one per joint)"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    // The core reads no files: a spec whose file is unread is refused by name.
    let arm = sacm_io::urdf::load_urdf_file(
        &repo("fixtures/mujoco/light_wrist_panda.urdf"),
        &Default::default(),
    )
    .unwrap();
    let mut spec = sacm_core::config::ControllerSpec::OpenLoop(sacm_core::config::OpenLoopSpec {
        file: Some("tau.csv".into()),
        ..Default::default()
    });
    let ctx = sacm_core::config::BuildContext {
        period: 1e-3,
        q0: &[0.0; 7],
        acceleration_measured: false,
        path: &[],
    };
    let e = sacm_core::config::build_controller(&arm, &mut spec, &ctx)
        .err()
        .expect("an error")
        .to_string();
    assert!(
        e.starts_with("controller.file is 'tau.csv' (unread)"),
        "{e}"
    );
}
