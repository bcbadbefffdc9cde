//! The payload as the estimated object (`estimate = "payload"`, `"payload-point-mass"`) on
//! the committed URDF arms: the parameterisation (the tip body's columns, the payload itself
//! as `theta`, what a planar arm cannot see), the truth it reports of a plant carrying a
//! payload, the consistent hand-over to an adaptive law, the default on a URDF arm, and the
//! identification of a 1.5 kg point mass on the Panda by the PD + torque estimator.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};
use sacm_core::config::{
    build_adaptive_law, AdaptiveSpec, BuildContext, ControllerSpec, EstimateSpec,
};
use sacm_core::estimation::consistency::ConsistencyProjection;
use sacm_core::estimation::{
    payload_report, FrictionColumns, Parameterization, PayloadKind, Unknowns,
};
use sacm_core::model::{Model, Payload};
use sacm_core::spatial::{rpy, Se3};
use sacm_io::load_model;
use sacm_io::resolve::resolve;
use sacm_io::scenario::parse_scenario;
use sacm_io::urdf::{load_urdf_str, UrdfOptions};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn panda() -> Model {
    let locks = [
        ("panda_finger_joint1".to_string(), 0.02),
        ("panda_finger_joint2".to_string(), 0.02),
    ];
    load_model(&repo("models/urdf/panda/panda.urdf"), &locks).unwrap()
}

const NAMES: [&str; 10] = [
    "m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz",
];

#[test]
fn the_payload_is_the_tip_body_and_fully_identifiable_on_the_panda_and_the_ur5() {
    let ur5 = load_model(&repo("models/urdf/ur5/ur5.urdf"), &[]).unwrap();
    for (model, tip) in [(panda(), "panda_link7"), (ur5, "wrist_3_link")] {
        let par =
            Parameterization::new(&model, &Unknowns::Payload, FrictionColumns::default()).unwrap();
        let pl = par.payload().unwrap();
        assert_eq!(model.joints()[pl.body].body, tip);
        assert_eq!(pl.kind, PayloadKind::Rigid);
        let want: Vec<String> = NAMES.iter().map(|n| format!("payload.{n}")).collect();
        assert_eq!(par.names(), &want[..]);
        let (ind, dep) = pl.identifiable(&par);
        assert_eq!((ind, dep), (NAMES.to_vec(), vec![]));
        // The a priori estimate is no payload.
        let mut theta = vec![0.0; par.count()];
        par.theta_of(&model, &mut theta);
        assert!(theta.iter().all(|x| *x == 0.0), "{theta:?}");
        let pm = Parameterization::new(
            &model,
            &Unknowns::PayloadPointMass,
            FrictionColumns::default(),
        )
        .unwrap();
        assert_eq!(pm.names(), &want[..4]);
    }
}

/// A planar arm (every axis along z, gravity along them) moves its tip body in the plane
/// only: the payload's `mc_z` and every second moment but `I_zz` never act.
#[test]
fn a_planar_arm_identifies_only_the_in_plane_payload() {
    let link = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
            <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str, x: f64| {
        format!(
            r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
            <origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit effort="10" lower="-3" upper="3" velocity="3"/></joint>"#
        )
    };
    let urdf = format!(
        r#"<robot name="planar"><link name="base"/>{}{}{}{}</robot>"#,
        joint("j1", "base", "l1", 0.0),
        link("l1"),
        joint("j2", "l1", "l2", 0.4),
        link("l2"),
    );
    let model = load_urdf_str(&urdf, "planar.urdf", &UrdfOptions::default()).unwrap();
    let par =
        Parameterization::new(&model, &Unknowns::Payload, FrictionColumns::default()).unwrap();
    let pl = par.payload().unwrap();
    let (ind, dep) = pl.identifiable(&par);
    assert_eq!(ind, vec!["m", "mc_x", "mc_y", "I_zz"]);
    assert_eq!(dep, vec!["mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz"]);
    // theta holds combinations, not the payload: no projection at the hand-over...
    let mut theta = vec![-1.0, 0.1, 0.0, 0.01];
    assert!(!par.project_payload(&mut theta));
    assert_eq!(theta, vec![-1.0, 0.1, 0.0, 0.01]);
    // ... the report projects its representative (the unseen entries zero) instead.
    let r = payload_report(&par, &model, &theta, None).unwrap().unwrap();
    assert!(!r.consistent);
    assert_eq!(r.not_identifiable, dep);
    assert!(r.reported.validate("reported").is_ok());
    assert_eq!(r.estimate.mass, -1.0);
}

/// `theta_of` of a plant carrying a rigid payload is that payload (to the rounding of
/// adding it to the link and taking the link away), and applying it gives the plant's tip.
#[test]
fn theta_of_a_plant_with_an_attached_payload_is_the_payload() {
    let prior = panda();
    let body = prior.body_index("panda_link7").unwrap();
    let payload = Payload::rigid(
        "tool",
        body,
        0.8,
        Vector3::new(0.01, -0.02, 0.05),
        Matrix3::new(
            0.004, 0.0002, -0.0001, 0.0002, 0.003, 0.0003, -0.0001, 0.0003, 0.002,
        ),
        Se3::new(rpy(0.2, -0.4, 0.7), Vector3::new(0.0, 0.01, 0.15)),
    );
    let mut plant = prior.clone();
    plant.attach_payload(payload.clone()).unwrap();
    let par =
        Parameterization::new(&prior, &Unknowns::Payload, FrictionColumns::default()).unwrap();
    let mut theta = vec![0.0; par.count()];
    par.theta_of(&plant, &mut theta);
    let own = prior.own_inertia(body).parameters();
    let want = payload.inertia.parameters();
    for k in 0..10 {
        // (own + payload) - own: two roundings of numbers up to |own| + |payload|.
        let bound = 2.0 * f64::EPSILON * (own[k].abs() + want[k].abs());
        assert!(
            (theta[k] - want[k]).abs() <= bound,
            "{}: {} vs {}",
            NAMES[k],
            theta[k],
            want[k]
        );
    }
    let mut model = prior.clone();
    par.apply(&theta, &mut model);
    let (a, b) = (
        model.inertia(body).parameters(),
        plant.inertia(body).parameters(),
    );
    for k in 0..10 {
        assert!((a[k] - b[k]).abs() <= 4.0 * f64::EPSILON * b[k].abs().max(want[k].abs()));
    }
    // The point-mass form takes m and m c, and its model carries the point's inertia.
    let pm = Parameterization::new(
        &prior,
        &Unknowns::PayloadPointMass,
        FrictionColumns::default(),
    )
    .unwrap();
    let c = Vector3::new(0.03, -0.02, 0.17);
    let mut model = prior.clone();
    pm.apply(&[1.5, 1.5 * c.x, 1.5 * c.y, 1.5 * c.z], &mut model);
    let got = model.inertia(body).sub(prior.own_inertia(body));
    let point = sacm_core::model::Inertia::point_mass(1.5, c).parameters();
    for (k, (g, w)) in got.parameters().iter().zip(&point).enumerate() {
        assert!((g - w).abs() <= 1e-15, "{}: {g} vs {w}", NAMES[k]);
    }
}

/// An adaptive law taking over an inconsistent payload estimate starts from its projection
/// (mass and centre of mass kept), and counts it; a consistent one is taken as it is.
#[test]
fn the_hand_over_to_an_adaptive_law_is_consistent() {
    let model = panda();
    let q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let ctx = BuildContext {
        period: 1e-3,
        q0: &q0,
        acceleration_measured: true,
        path: &[],
    };
    let mut spec = AdaptiveSpec {
        estimate: EstimateSpec::Named("payload".into()),
        ..Default::default()
    };
    let mut law = build_adaptive_law(&model, &mut spec, &ctx, "controller").unwrap();
    // A point mass of 1.5 kg with a second moment about its centre that breaks the triangle
    // inequality (principal moments 0.001, 0.001, 0.01).
    let c = Vector3::new(0.03, -0.02, 0.17);
    let bad = sacm_core::model::Inertia::from_mass_com_inertia(
        1.5,
        c,
        Matrix3::from_diagonal(&Vector3::new(0.001, 0.001, 0.01)),
    );
    let mut theta = vec![0.0; law.theta().len()];
    bad.write_parameters(&mut theta);
    law.restart_from(&theta);
    let mut got = [0.0; 10];
    got.copy_from_slice(&law.theta()[..10]);
    assert_eq!(&got[..4], &theta[..4], "mass and first moment kept");
    assert!(ConsistencyProjection::mass_and_com_first().is_consistent(&got));
    assert_eq!(law.counters().consistency_projections, 1);
    let good = sacm_core::model::Inertia::point_mass(1.5, c);
    good.write_parameters(&mut theta);
    law.restart_from(&theta);
    assert_eq!(law.theta(), &theta[..]);
    assert_eq!(law.counters().consistency_projections, 1);
}

const OFFSET: [f64; 3] = [0.03, -0.02, 0.17];

/// PD with gravity compensation and the torque estimator on the Panda, a 1.5 kg point mass
/// attached to `panda_link7` at [`OFFSET`] at t = 0, 10 s of the harmonic path around the
/// ready pose; `extra` adds to `[controller.estimator]`.
fn pd_estimator_scenario(extra: &str) -> String {
    format!(
        r#"name = "panda-payload"
duration = 10.0
[model]
name = "{}"
lock = [{{ joint = "panda_finger_joint1", value = 0.02 }}, {{ joint = "panda_finger_joint2", value = 0.02 }}]
[controller]
kind = "pd"
gravity_compensation = true
[controller.estimator]
{extra}
[trajectory]
kind = "harmonic"
A = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
B = [0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15]
phi = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
omega = 0.9
multipliers = [[4.0, 3.0], [3.0, 2.0], [2.0, 1.0], [4.0, 3.0], [3.0, 2.0], [2.0, 1.0], [4.0, 3.0]]
[[event]]
kind = "attach"
t = 0.0
name = "box"
mass = 1.5
position = [{}, {}, {}]
"#,
        repo("models/urdf/panda/panda.urdf"),
        OFFSET[0],
        OFFSET[1],
        OFFSET[2]
    )
}

#[test]
fn the_panda_identifies_a_point_mass_payload_with_either_form() {
    for (extra, estimate) in [
        ("", "payload"),
        ("estimate = \"payload-point-mass\"", "payload-point-mass"),
    ] {
        let s = parse_scenario(&pd_estimator_scenario(extra), "test", &[]).unwrap();
        let mut r = resolve(&s).unwrap();
        // The default on a URDF arm is the payload, written back.
        let ControllerSpec::Pd(pd) = &r.scenario.controller else {
            panic!("not a PD controller")
        };
        let est = pd.estimator.as_ref().unwrap();
        assert_eq!(est.estimate, EstimateSpec::Named(estimate.into()));
        let out = r.simulation.run(&mut |_| {});
        assert!(out.stop.is_horizon(), "{estimate}: {}", out.stop.describe());
        let last = |c: &str| *out.tape.column(c).unwrap().last().unwrap();
        // The truth the tape records is the attached payload itself, to the rounding of
        // adding it to the link and taking the link away.
        let truth = [1.5, 1.5 * OFFSET[0], 1.5 * OFFSET[1], 1.5 * OFFSET[2]];
        let own = r.simulation.plant.model.own_inertia(6).parameters();
        for (k, n) in ["m", "mc_x", "mc_y", "mc_z"].iter().enumerate() {
            let t = last(&format!("true_payload.{n}"));
            let bound = 2.0 * f64::EPSILON * (own[k].abs() + truth[k].abs());
            assert!(
                (t - truth[k]).abs() <= bound,
                "{estimate} true_payload.{n} {t}"
            );
        }
        let m = last("hat_payload.m");
        let com = Vector3::new(
            last("hat_payload.mc_x"),
            last("hat_payload.mc_y"),
            last("hat_payload.mc_z"),
        ) / m;
        assert!((m - 1.5).abs() <= 0.02 * 1.5, "{estimate}: mass {m}");
        let err = (com - Vector3::from(OFFSET)).norm();
        assert!(
            err <= 0.01,
            "{estimate}: centre of mass {com:?}, {err} m off"
        );
        println!(
            "{estimate}: mass {m:.6} kg, centre of mass {:.2} mm off",
            1e3 * err
        );
    }
}

#[test]
fn the_default_estimate_is_the_last_body_on_the_thesis_arm_and_the_point_mass_needs_the_torque_estimator(
) {
    let thesis = "name = \"t\"\nduration = 0.01\n[model]\nname = \"thesis-arm\"\n[controller]\nkind = \"pd\"\n[controller.estimator]\n[trajectory]\nkind = \"setpoint\"\nq = [0.0, 0.5, -0.5]\n";
    let r = resolve(&parse_scenario(thesis, "test", &[]).unwrap()).unwrap();
    let ControllerSpec::Pd(pd) = &r.scenario.controller else {
        panic!("not a PD controller")
    };
    assert_eq!(
        pd.estimator.as_ref().unwrap().estimate,
        EstimateSpec::Named("last-body".into())
    );
    let s = parse_scenario(
        &pd_estimator_scenario("estimate = \"payload-point-mass\"\nkind = \"energy\""),
        "test",
        &[],
    )
    .unwrap();
    let e = resolve(&s).err().expect("refused").to_string();
    assert!(
        e.contains("controller.estimator.estimate")
            && e.contains("payload-point-mass")
            && e.contains("torque"),
        "{e}"
    );
}
