//! The model's joint limits in a run: URDF effort limits are the default torque limits,
//! velocity limits the default divergence bound, and a reference outside the position or
//! velocity limits is refused before the run, naming the joint, the time and the value.

use sacm_io::resolve::resolve;
use sacm_io::scenario::parse_scenario;

fn panda(trajectory: &str, extra: &str) -> String {
    format!(
        r#"
name = "panda-limits"
duration = 1.0
[model]
name = "{root}/models/urdf/panda/panda.urdf"
lock = [{{ joint = "panda_finger_joint1", value = 0.02 }}, {{ joint = "panda_finger_joint2", value = 0.02 }}]
[controller]
kind = "pd"
gravity_compensation = true
[trajectory]
{trajectory}
{extra}
"#,
        root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    )
}

const READY: &str = r#"kind = "setpoint"
q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]"#;

#[test]
fn urdf_effort_and_velocity_limits_are_the_defaults() {
    let s = parse_scenario(&panda(READY, ""), "panda", &[]).unwrap();
    let r = resolve(&s).unwrap();
    assert_eq!(
        r.scenario.actuators.torque_limit,
        Some(vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
    );
    assert_eq!(
        r.scenario.limits.velocity,
        Some(vec![2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
    );
    assert_eq!(r.simulation.cfg.velocity_bound, r.scenario.limits.velocity);
    // Overridable.
    let s = parse_scenario(
        &panda(
            READY,
            "[actuators]\ntorque_limit = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
        ),
        "panda",
        &[],
    )
    .unwrap();
    assert_eq!(
        resolve(&s).unwrap().scenario.actuators.torque_limit,
        Some(vec![1.0; 7])
    );
    // The gains were derived from the arm (none given).
    let k = match &r.scenario.controller {
        sacm_io::scenario::ControllerSpec::Pd(p) => p.kp.clone(),
        _ => unreachable!(),
    };
    assert_eq!(k.len(), 7);
}

#[test]
fn a_reference_outside_the_joint_limits_is_refused_before_the_run() {
    // Joint 4 of the Panda is limited to [-3.0718, -0.0698] rad.
    let outside = r#"kind = "quintic"
from = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
to = [0.0, -0.785, 0.0, -3.2, 0.0, 1.571, 0.785]
t0 = 0.0
t1 = 1.0"#;
    let s = parse_scenario(&panda(outside, ""), "panda", &[]).unwrap();
    let e = resolve(&s).err().unwrap().to_string();
    assert!(
        e.contains("panda_joint4") && e.contains("position") && e.contains("t = 0."),
        "{e}"
    );
    // Inside the positions but too fast: 1.2 rad in 0.1 s peaks at 22.5 rad/s.
    let fast = r#"kind = "quintic"
from = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
to = [1.2, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
t0 = 0.0
t1 = 0.1"#;
    let s = parse_scenario(&panda(fast, ""), "panda", &[]).unwrap();
    let e = resolve(&s).err().unwrap().to_string();
    assert!(e.contains("panda_joint1") && e.contains("velocity"), "{e}");
}

fn resolved_harmonic(model: &str, lock: &str) -> sacm_io::resolve::Resolved {
    let text = format!(
        r#"
name = "exciting"
duration = 2.0
[model]
name = "{model}"
{lock}
[controller]
kind = "pd"
gravity_compensation = true
[trajectory]
kind = "harmonic"
"#
    );
    resolve(&parse_scenario(&text, "exciting", &[]).unwrap()).unwrap()
}

#[test]
fn the_default_exciting_trajectory_uses_at_most_half_of_every_limit() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let panda_lock = r#"lock = [{ joint = "panda_finger_joint1", value = 0.02 }, { joint = "panda_finger_joint2", value = 0.02 }]"#;
    for (model, lock) in [
        (format!("{root}/models/urdf/panda/panda.urdf"), panda_lock),
        (format!("{root}/models/urdf/ur5/ur5.urdf"), ""),
        ("puma560".to_string(), ""),
    ] {
        let r = resolved_harmonic(&model, lock);
        let plant = sacm_io::resolve::plant_model(&r.scenario).unwrap();
        let sacm_io::scenario::TrajectorySpec::Harmonic {
            a,
            b,
            phi,
            omega,
            multipliers,
        } = &r.scenario.trajectory
        else {
            unreachable!()
        };
        let (omega, k) = (omega.unwrap(), multipliers.clone().unwrap());
        assert_eq!(
            (a.len(), b.len(), phi.len()),
            (plant.dof(), plant.dof(), plant.dof())
        );
        for (i, j) in plant.joints().iter().enumerate() {
            assert!(b[i] > 0.0, "{model}: joint {i} does not move");
            if let (Some(lo), Some(hi)) = (j.limits.lower, j.limits.upper) {
                assert!((a[i] - 0.5 * (lo + hi)).abs() < 1e-12);
                assert!(2.0 * b[i] <= 0.25 * (hi - lo) + 1e-12, "{model}: joint {i}");
            }
            if let Some(v) = j.limits.velocity {
                assert!(b[i] * omega * (k[i][0] + k[i][1]) <= 0.5 * v + 1e-12);
            }
        }
    }
}

#[test]
fn a_pd_whose_coupled_sampled_loop_is_unstable_is_refused() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let lock = r#"lock = [{ joint = "panda_finger_joint1", value = 0.02 }, { joint = "panda_finger_joint2", value = 0.02 }]"#;
    let r = resolved_harmonic(&format!("{root}/models/urdf/panda/panda.urdf"), lock);
    let (kp, kv) = match &r.scenario.controller {
        sacm_io::scenario::ControllerSpec::Pd(p) => (p.kp.clone(), p.kv.clone()),
        _ => unreachable!(),
    };
    // The derived gains' coupled loop is stable ...
    let plant = sacm_io::resolve::plant_model(&r.scenario).unwrap();
    let q0 = r.simulation.q0.clone();
    assert!(sacm_core::config::coupled_loop_radius(&plant, &q0, &kp, &kv, 1e-3).unwrap() < 1.0);
    // ... five times the damping is not (the wrist's kv passes 2 m / T).
    let kv5: Vec<String> = kv.iter().map(|x| format!("{}", 5.0 * x)).collect();
    let set = format!("controller.kv=[{}]", kv5.join(", "));
    let text = toml::to_string(&r.scenario).unwrap();
    let e = match resolve(&parse_scenario(&text, "x", &[set]).unwrap()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("five times the derived kv was accepted"),
    };
    assert!(e.contains("controller.kv[") || e.contains("coupled"), "{e}");
}
