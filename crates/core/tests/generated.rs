//! The generated dynamics kernels (`dynamics::generated`) against the generic recursions:
//! the same accelerations (ABA) and torques (RNEA) to rounding on random states, inertias,
//! armatures and gravity; the same `Singular` error; and a kernel is only picked for its own
//! structure.

mod common;

use common::{random_inertia, random_state, random_tree, rng, scale};
use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use sacm_core::dynamics::kinematics::KinematicsWs;
use sacm_core::dynamics::{aba, forward_kinematics, rnea, DynError, Workspace};
use sacm_core::model::builtin::builtin;
use sacm_core::model::dh::{model_from_dh, DhConvention, DhLink};
use sacm_core::model::Model;
use sacm_core::spatial::Se3;
use std::f64::consts::FRAC_PI_2;

/// Largest difference between the kernels and the generic recursions, relative to the
/// largest entry (at least 1), over 200 random states: (ABA, RNEA); forward kinematics (every
/// body's pose in its parent and in the world) is asserted within 1e-14.
fn compare(model: &Model, seed: u64) -> (f64, f64) {
    assert!(
        model.generated_kernel().is_some(),
        "{}: no kernel",
        model.name()
    );
    let mut generic = model.clone();
    generic.set_generated_kernels(false);
    assert!(generic.generated_kernel().is_none());
    let n = model.dof();
    let mut ws = Workspace::new(model);
    let (mut kin, mut kin_generic) = (KinematicsWs::new(model), KinematicsWs::new(model));
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let (mut worst_fd, mut worst_id) = (0.0f64, 0.0f64);
    for s in 0..200 {
        let st = random_state(seed * 1000 + s, n);
        aba(&generic, &mut ws.aba, &st.q, &st.qd, &st.tau, &mut a).unwrap();
        aba(model, &mut ws.aba, &st.q, &st.qd, &st.tau, &mut b).unwrap();
        let sc = scale(&a);
        for i in 0..n {
            worst_fd = worst_fd.max((a[i] - b[i]).abs() / sc);
        }
        rnea(&generic, &mut ws.rnea, &st.q, &st.qd, &st.qdd, &mut a).unwrap();
        rnea(model, &mut ws.rnea, &st.q, &st.qd, &st.qdd, &mut b).unwrap();
        let sc = scale(&a);
        for i in 0..n {
            worst_id = worst_id.max((a[i] - b[i]).abs() / sc);
        }
        forward_kinematics(&generic, &mut kin_generic, &st.q).unwrap();
        forward_kinematics(model, &mut kin, &st.q).unwrap();
        for i in 0..n {
            for (x, y) in [
                (&kin.li[i], &kin_generic.li[i]),
                (&kin.o[i], &kin_generic.o[i]),
            ] {
                let d = (x.rot - y.rot)
                    .abs()
                    .max()
                    .max((x.trans - y.trans).abs().max());
                assert!(
                    d < 1e-14,
                    "{}: body {i} pose differs by {d:e}",
                    model.name()
                );
            }
        }
    }
    (worst_fd, worst_id)
}

/// The thesis arm's kernel serves its three parameter sets; the PUMA 560's serves the arm with
/// and without motor armature.
#[test]
fn builtin_models_run_their_kernels_to_rounding() {
    for (name, kernel) in [
        ("thesis-arm-4.79", "thesis_arm"),
        ("thesis-arm-4.81", "thesis_arm"),
        ("thesis-arm-5.40", "thesis_arm"),
        ("puma560", "puma560"),
        ("puma560-rigid", "puma560"),
    ] {
        let model = builtin(name).unwrap();
        assert_eq!(model.generated_kernel(), Some(kernel), "{name}");
        let (fd, id) = compare(&model, 1);
        eprintln!("{name}: largest relative difference {fd:e} (aba), {id:e} (rnea)");
        assert!(
            fd < 1e-12 && id < 1e-12,
            "{name}: generated vs generic differ by {fd:e} (aba), {id:e} (rnea)"
        );
    }
}

#[test]
fn generated_kernel_equals_aba_for_random_inertias_and_armature() {
    // Every body gets a general inertia (off-diagonal terms, offset centre of mass) and an
    // armature: nothing of the thesis arm's point masses is baked into the kernel.
    let mut r = rng(7);
    for trial in 0..20 {
        let mut model = builtin(if trial % 2 == 0 {
            "thesis-arm"
        } else {
            "puma560"
        })
        .unwrap();
        for i in 0..model.dof() {
            model.set_body_inertia(i, random_inertia(&mut r)).unwrap();
            model.set_armature(i, r.random_range(0.0..0.5)).unwrap();
        }
        model
            .set_gravity(Vector3::new(0.0, 0.0, -r.random_range(1.0..12.0)))
            .unwrap();
        let (fd, id) = compare(&model, 100 + trial);
        assert!(
            fd < 1e-12 && id < 1e-12,
            "trial {trial}: differ by {fd:e} (aba), {id:e} (rnea)"
        );
    }
}

#[test]
fn generated_kernel_reports_a_singular_joint_as_aba_does() {
    let mut model = builtin("thesis-arm").unwrap();
    model.set_body_parameters_unchecked(2, &[0.0; 10]);
    let mut generic = model.clone();
    generic.set_generated_kernels(false);
    let mut out = [0.0; 3];
    let st = random_state(3, 3);
    let mut ws = Workspace::new(&model);
    let ea = aba(&generic, &mut ws.aba, &st.q, &st.qd, &st.tau, &mut out).unwrap_err();
    let eg = aba(&model, &mut ws.aba, &st.q, &st.qd, &st.tau, &mut out).unwrap_err();
    match (&ea, &eg) {
        (
            DynError::Singular { joint: ja, .. },
            DynError::Singular {
                joint: jg, value, ..
            },
        ) => {
            assert_eq!(ja, jg);
            assert_eq!(*value, 0.0);
        }
        _ => panic!("expected two Singular errors, got {ea:?} and {eg:?}"),
    }
}

#[test]
fn a_kernel_is_picked_only_for_its_own_structure() {
    // The thesis arm's DH table with a twist of pi/2 + 1e-6 on joint 1: a rotation entry is
    // no longer within the folding tolerance of 0 or 1.
    let z = Matrix3::zeros();
    let table = |alpha: f64, d2: f64| {
        [
            DhLink::revolute("joint1", 0.0, 0.0, 0.0, alpha),
            DhLink::revolute("joint2", 0.0, d2, 1.0, 0.0).with_dynamics(
                10.0,
                Vector3::new(-0.4, 0.0, 0.0),
                z,
            ),
            DhLink::revolute("joint3", 0.0, 0.0, 0.6, 0.0).with_dynamics(
                15.0,
                Vector3::new(-0.35, 0.0, 0.0),
                z,
            ),
        ]
    };
    let build = |alpha: f64, d2: f64| {
        model_from_dh(
            "variant",
            DhConvention::Standard,
            &table(alpha, d2),
            Se3::identity(),
            Se3::identity(),
            Vector3::new(0.0, 0.0, -9.81),
        )
        .unwrap()
    };
    assert!(build(FRAC_PI_2, 0.0).generated_kernel().is_some());
    assert!(build(FRAC_PI_2 + 1e-6, 0.0).generated_kernel().is_none());
    // A non-zero offset along joint 2's axis is a translation entry the kernel takes as 0.
    assert!(build(FRAC_PI_2, 0.1).generated_kernel().is_none());
    assert!(random_tree(5, 3).generated_kernel().is_none());
    // Gravity with a horizontal component is another structure.
    let mut m = build(FRAC_PI_2, 0.0);
    m.set_gravity(Vector3::new(1.0, 0.0, -9.81)).unwrap();
    assert!(m.generated_kernel().is_none());
    m.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    assert!(m.generated_kernel().is_some());
}
