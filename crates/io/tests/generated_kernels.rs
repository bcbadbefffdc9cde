//! The generated kernels of the URDF arms (Panda with locked fingers, UR5) against the generic
//! recursions (both traced forward dynamics), forward kinematics and the tip position on random states, random armatures and the URDFs' own inertias. (The thesis arm
//! and the PUMA 560 are checked in sacm-core's `tests/generated.rs`; every kernel is also
//! checked against Pinocchio in `tests/pinocchio_oracle.rs`.)

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sacm_core::dynamics::generated::GeneratedForward;
use sacm_core::dynamics::kinematics::{frame_position, frame_position_at, KinematicsWs};
use sacm_core::dynamics::{aba, forward_kinematics, rnea, Workspace};
use sacm_core::Model;
use sacm_io::urdf::{load_urdf_file, UrdfOptions};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn largest_difference(model: &Model, seed: u64) -> (f64, f64) {
    let mut generic = model.clone();
    generic.set_generated_kernels(false);
    // The default forward dynamics (the traced CRBA) and the traced ABA.
    let mut traced_aba = model.clone();
    traced_aba.set_generated_forward(GeneratedForward::Aba);
    let n = model.dof();
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut ws = Workspace::new(model);
    let (mut kin, mut kin_generic) = (KinematicsWs::new(model), KinematicsWs::new(model));
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let (mut fd, mut id) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let mut v = |lo: f64, hi: f64| (0..n).map(|_| r.random_range(lo..hi)).collect::<Vec<_>>();
        let (q, qd, qdd, tau) = (v(-3.0, 3.0), v(-2.0, 2.0), v(-4.0, 4.0), v(-20.0, 20.0));
        let rel = |x: &[f64], y: &[f64]| {
            let s = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            x.iter()
                .zip(y)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs() / s))
        };
        aba(&generic, &mut ws.aba, &q, &qd, &tau, &mut a).unwrap();
        aba(model, &mut ws.aba, &q, &qd, &tau, &mut b).unwrap();
        fd = fd.max(rel(&a, &b));
        aba(&traced_aba, &mut ws.aba, &q, &qd, &tau, &mut b).unwrap();
        fd = fd.max(rel(&a, &b));
        let tip = model.tip_frame();
        let p = frame_position_at(model, &mut kin, &q, tip).unwrap();
        forward_kinematics(&generic, &mut kin_generic, &q).unwrap();
        let d = (p - frame_position(&generic, &kin_generic, tip))
            .abs()
            .max();
        assert!(d < 1e-14, "tip position differs by {d:e}");
        rnea(&generic, &mut ws.rnea, &q, &qd, &qdd, &mut a).unwrap();
        rnea(model, &mut ws.rnea, &q, &qd, &qdd, &mut b).unwrap();
        id = id.max(rel(&a, &b));
        forward_kinematics(&generic, &mut kin_generic, &q).unwrap();
        forward_kinematics(model, &mut kin, &q).unwrap();
        for i in 0..n {
            for (x, y) in [
                (&kin.li[i], &kin_generic.li[i]),
                (&kin.o[i], &kin_generic.o[i]),
            ] {
                let d = (x.rot - y.rot)
                    .abs()
                    .max()
                    .max((x.trans - y.trans).abs().max());
                assert!(d < 1e-14, "body {i} pose differs by {d:e}");
            }
        }
    }
    (fd, id)
}

#[test]
fn urdf_arms_kernels_equal_the_generic_recursions() {
    let locked = UrdfOptions {
        locks: vec![
            ("panda_finger_joint1".into(), 0.02),
            ("panda_finger_joint2".into(), 0.02),
        ],
        ..Default::default()
    };
    let cases = [
        ("models/urdf/panda/panda.urdf", locked, "panda_arm"),
        ("models/urdf/ur5/ur5.urdf", UrdfOptions::default(), "ur5"),
        ("models/urdf/ur10/ur10.urdf", UrdfOptions::default(), "ur5"),
    ];
    let mut r = ChaCha8Rng::seed_from_u64(11);
    for (path, opts, kernel) in cases {
        let mut model = load_urdf_file(&repo(path), &opts).unwrap();
        assert_eq!(model.generated_kernel(), Some(kernel), "{path}");
        for i in 0..model.dof() {
            model.set_armature(i, r.random_range(0.0..0.3)).unwrap();
        }
        let (fd, id) = largest_difference(&model, 5);
        eprintln!("{path}: largest relative difference {fd:e} (aba), {id:e} (rnea)");
        assert!(
            fd < 1e-12 && id < 1e-12,
            "{path}: {fd:e} (aba), {id:e} (rnea)"
        );
    }
}
