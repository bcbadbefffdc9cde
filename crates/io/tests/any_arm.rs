//! The built-in switching cycle on a URDF arm with nothing but its model named: the arm's
//! own derived defaults (gains, tolerances, the payload it is sized for, the exciting
//! trajectory), the thesis arm's setup kept in the scenario's overlay for the thesis arm.

mod common;

use common::repo;
use sacm_core::control::{EventData, Mode};
use sacm_core::dynamics::rnea::{gravity_torque, RneaWs};
use sacm_core::model::Payload;
use sacm_core::sim::metrics::summarize;
use sacm_io::resolve::resolve;
use sacm_io::scenario::{load_scenario, EventSpec};

/// The acceptance of the "any arm" cycle: run to the horizon, both changes detected within
/// 50 ms, no false alarm; at the return to adaptive mode after the grasp the payload mass
/// within 2 % and its centre of mass within 1 cm of the truth; after the drop at most 2 % of
/// the grasped mass.
fn assert_any_arm_cycle(label: &str, sets: &[String]) {
    let s = load_scenario("switching-cycle", sets).unwrap();
    let mut r = resolve(&s).unwrap();
    let (mass, position) = match &r.scenario.events[0] {
        EventSpec::Attach {
            mass: Some(m),
            position: Some(p),
            ..
        } => (*m, *p),
        other => panic!("{label}: the grasp is an attach with its defaults spelt out: {other:?}"),
    };
    let out = r.simulation.run(&mut |_| {});
    assert!(out.stop.is_horizon(), "{label}: {}", out.stop.describe());
    let sum = summarize(
        &out.tape,
        &out.events,
        &out.saturated_steps,
        out.control_period,
        &r.metrics,
    );
    let sw = sum.switching.unwrap();
    assert_eq!(sw.false_alarms, 0, "{label}: {sw:?}");
    assert_eq!(sw.changes.len(), 2, "{label}");
    for c in &sw.changes {
        let d = c.detection_delay.unwrap_or(f64::INFINITY);
        println!(
            "{label}: change at {} s detected after {:.0} ms",
            c.t,
            1e3 * d
        );
        assert!(d <= 0.05, "{label}: {c:?}");
        assert!(c.back_to_adaptive_after.is_some(), "{label}: {c:?}");
    }
    let col = |n: &str| {
        out.tape
            .column(n)
            .unwrap_or_else(|| panic!("{label}: no {n}"))
    };
    let (m, mcx, mcy, mcz) = (
        col("hat_payload.m"),
        col("hat_payload.mc_x"),
        col("hat_payload.mc_y"),
        col("hat_payload.mc_z"),
    );
    let returns: Vec<f64> = out
        .events
        .iter()
        .filter_map(|e| match e.data {
            EventData::Switch {
                to: Mode::Adaptive, ..
            } => Some(e.t),
            _ => None,
        })
        .collect();
    let at = |t: f64| ((t / out.control_period).round() as usize).min(m.len() - 1);
    let after_grasp = returns.iter().find(|&&t| t > 8.0 && t < 16.0).unwrap();
    let k = at(*after_grasp);
    let com = [mcx[k] / m[k], mcy[k] / m[k], mcz[k] / m[k]];
    let dc = (0..3)
        .map(|i| (com[i] - position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    println!(
        "{label}: after the grasp {:.4} kg (truth {mass:.4}), centre of mass off by {:.2} mm",
        m[k],
        1e3 * dc
    );
    assert!((m[k] - mass).abs() <= 0.02 * mass, "{label}");
    assert!(dc <= 0.01, "{label}: {com:?} against {position:?}");
    let after_drop = returns.iter().find(|&&t| t > 16.0).unwrap();
    let k = at(*after_drop);
    println!("{label}: after the drop {:.5} kg", m[k]);
    assert!(m[k].abs() <= 0.02 * mass, "{label}");
}

#[test]
fn the_switching_cycle_runs_on_the_panda_with_nothing_but_its_model_named() {
    assert_any_arm_cycle(
        "Panda",
        &[
            format!("model.name=\"{}\"", repo("models/urdf/panda/panda.urdf")),
            "model.lock=[{joint=\"panda_finger_joint1\",value=0.02},{joint=\"panda_finger_joint2\",value=0.02}]".into(),
        ],
    );
}

#[test]
fn the_switching_cycle_runs_on_the_ur5_with_nothing_but_its_model_named() {
    assert_any_arm_cycle(
        "UR5",
        &[format!(
            "model.name=\"{}\"",
            repo("models/urdf/ur5/ur5.urdf")
        )],
    );
}

#[test]
fn the_switching_cycle_runs_on_the_z1_with_its_urdf_friction() {
    assert_any_arm_cycle(
        "Z1",
        &[
            format!("model.name=\"{}\"", repo("models/urdf/z1/z1.urdf")),
            "model.lock=[{joint=\"jointGripper\",value=0.0}]".into(),
        ],
    );
}

/// The xArm7's URDF damps every joint (10, 5 and 2 N m s/rad on links down to 0.17 kg): the
/// Slotine-Li family's friction compensation on the reference velocity keeps its last joint
/// from running away in adaptive mode (with `b qd` on the measured velocity it stopped at
/// 2.68 s, joint 7 at 3.23 rad/s).
#[test]
fn the_switching_cycle_runs_on_the_xarm7_with_its_stiff_urdf_damping() {
    assert_any_arm_cycle(
        "xArm7",
        &[format!(
            "model.name=\"{}\"",
            repo("models/urdf/xarm7/xarm7.urdf")
        )],
    );
}

/// The PUMA 560 built-in gives no effort or velocity limits: its exciting trajectory takes the
/// authority of an actuator sized for the arm's weight (without it the run stopped at 1 ms),
/// and as a published description its estimate is the payload.
#[test]
fn the_switching_cycle_runs_on_the_puma_560_without_actuator_limits() {
    assert_any_arm_cycle("PUMA 560", &["model.name=\"puma560\"".into()]);
}

/// Realistic sensors with the defaults derived for the arm (encoder counts and velocity
/// filter, docs/DEFAULTS.md).
#[test]
fn the_switching_cycle_runs_on_the_ur5_with_realistic_sensors_derived_for_it() {
    assert_any_arm_cycle(
        "UR5 realistic",
        &[
            format!("model.name=\"{}\"", repo("models/urdf/ur5/ur5.urdf")),
            "sensors.kind=\"realistic\"".into(),
        ],
    );
}

/// Every controller, with nothing but its kind named, runs a 10 s exciting trajectory to the
/// end on a damped, frictional arm (the xArm7): the thesis law and Craig-Hsu-Sastry through
/// their own adaptation gain, every law compensating the model's friction.
#[test]
fn every_controller_runs_on_a_frictional_urdf_arm_with_only_its_kind_named() {
    let urdf = repo("models/urdf/xarm7/xarm7.urdf");
    for controller in [
        "kind = \"pd\"",
        "kind = \"computed-torque\"",
        "kind = \"adaptive\"\nlaw = \"thesis\"",
        "kind = \"adaptive\"\nlaw = \"craig-hsu-sastry\"",
        "kind = \"adaptive\"\nlaw = \"slotine-li\"",
        "kind = \"adaptive\"\nlaw = \"composite\"",
        "kind = \"supervisor\"",
    ] {
        let text = format!(
            "name = \"k\"\nduration = 10.0\n[model]\nname = \"{urdf}\"\n[controller]\n{controller}\n"
        );
        let s = sacm_io::scenario::parse_scenario(&text, "k.toml", &[]).unwrap();
        let mut r = resolve(&s).unwrap();
        let out = r.simulation.run(&mut |_| {});
        assert!(
            out.stop.is_horizon(),
            "{controller}: {}",
            out.stop.describe()
        );
    }
}

/// The overlay `[arm."thesis-arm-5.40"]` applies to the thesis arm only: the thesis arm keeps
/// Figure 3.2's payload steps, another arm gets the attach and detach of its own payload.
#[test]
fn the_thesis_overlay_applies_to_the_thesis_arm_only() {
    let thesis = load_scenario("switching-cycle", &[]).unwrap();
    assert!(matches!(thesis.events[0], EventSpec::Payload { m, .. } if m == 25.0));
    assert!(thesis.plant.payload.is_some());
    let panda = load_scenario(
        "switching-cycle",
        &[format!(
            "model.name=\"{}\"",
            repo("models/urdf/panda/panda.urdf")
        )],
    )
    .unwrap();
    assert!(matches!(
        panda.events[0],
        EventSpec::Attach { mass: None, .. }
    ));
    assert!(matches!(panda.events[1], EventSpec::Detach { .. }));
    assert!(panda.plant.payload.is_none());
    // A --set still wins over the overlay.
    let s = load_scenario("switching-cycle", &["duration=3".into()]).unwrap();
    assert_eq!(s.duration, 3.0);
    assert!(matches!(s.events[0], EventSpec::Payload { .. }));
}

/// The payload an arm is sized for, checked by an independent computation: the static torque
/// the arm and that payload at its tip need at `q0` (RNEA on the model with the payload
/// attached at the tip frame) stays within half of every effort limit.
#[test]
fn the_payload_scale_needs_at_most_half_of_every_effort_limit() {
    for (arm, lock) in [
        (
            "models/urdf/panda/panda.urdf",
            vec![("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)],
        ),
        ("models/urdf/ur5/ur5.urdf", vec![]),
        ("models/urdf/ur10/ur10.urdf", vec![]),
    ] {
        let locks: Vec<(String, f64)> = lock.iter().map(|(j, v)| (j.to_string(), *v)).collect();
        let model = sacm_io::load_model(&repo(arm), &locks).unwrap();
        let n = model.dof();
        let q0 = vec![0.0; n];
        let m_s = sacm_core::config::payload_scale(&model, &q0).unwrap();
        assert!(m_s > 0.0 && m_s.is_finite(), "{arm}");
        let tip = &model.frames()[model.tip_frame()];
        let mut loaded = model.clone();
        loaded
            .attach_payload(Payload::point_mass("p", tip.body, m_s, tip.placement.trans))
            .unwrap();
        let mut g = vec![0.0; n];
        gravity_torque(&loaded, &mut RneaWs::new(&loaded), &q0, &mut g).unwrap();
        for (i, j) in model.joints().iter().enumerate() {
            let tau = j.limits.effort.unwrap();
            assert!(
                g[i].abs() <= 0.5 * tau * (1.0 + 1e-9),
                "{arm} joint {i}: {} > {}",
                g[i],
                0.5 * tau
            );
        }
        println!("{arm}: payload scale {m_s:.3} kg");
    }
}

/// The derived gains keep the sampled loop stable at every configuration of the planned path,
/// not only at `q0`. On the xArm7 the PD and Slotine-Li gains derived at `q0` alone are
/// unstable along part of its cycle's path (the adaptive loop's spectral radius reached 4.4 at
/// 3.1 s: joints 1 and 3 chattered at the Nyquist rate into their effort limits, which the
/// reversal mask then hid from the detector); the builder, given the path, lowers them.
#[test]
fn the_derived_gains_keep_the_xarm7s_loop_stable_along_its_path() {
    use sacm_core::config::{coupled_loop_radius, default_pd_gains, ControllerSpec};
    let urdf = repo("models/urdf/xarm7/xarm7.urdf");
    let s = load_scenario("switching-cycle", &[format!("model.name=\"{urdf}\"")]).unwrap();
    let mut r = resolve(&s).unwrap();
    let model = sacm_io::load_model(&urdf, &[]).unwrap();
    let period = 1e-3;
    let path = sacm_core::sim::limits::sample_path(
        r.simulation.trajectory.as_mut(),
        r.scenario.duration,
        400,
    )
    .unwrap();
    let ControllerSpec::Supervisor(sup) = &r.scenario.controller else {
        panic!("the cycle runs the supervisor");
    };
    let worst = |kp: &[f64], kv: &[f64]| {
        path.iter()
            .map(|q| coupled_loop_radius(&model, q, kp, kv, period).unwrap())
            .fold(0.0, f64::max)
    };
    let (lambda, kd) = (&sup.adaptive.lambda, sup.adaptive.kd.as_ref().unwrap());
    let kp_of = |kd: &[f64]| -> Vec<f64> { kd.iter().zip(lambda).map(|(k, l)| k * l).collect() };
    assert!(worst(&sup.pd.kp, &sup.pd.kv) < 1.0);
    assert!(worst(&kp_of(kd), kd) < 1.0);
    // Without the path: the same derivation at q0 alone leaves the loop unstable on it.
    let (kp0, kv0) = default_pd_gains(&model, &r.simulation.q0, &[], period).unwrap();
    assert!(worst(&kp0, &kv0) > 1.0);
}
