//! The generated dynamics kernels (`dynamics::generated`) against the generic recursions:
//! the same accelerations (both traced forward dynamics, the CRBA's and the ABA's) and torques
//! (RNEA) to rounding on random states, inertias, armatures and gravity, and after every kind
//! of parameter change (the kernels' hoisted constants follow them); the same tip position;
//! the same `Singular` error; and a kernel is only picked for its own structure.

mod common;

use common::{random_inertia, random_state, random_tree, rng, scale};
use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use sacm_core::dynamics::generated::GeneratedForward;
use sacm_core::dynamics::kinematics::{
    frame_position, frame_position_at, frame_positions_at, KinematicsWs,
};
use sacm_core::dynamics::{aba, forward_kinematics, rnea, DynError, Workspace};
use sacm_core::estimation::{FrictionColumns, Parameterization, Unknowns};
use sacm_core::model::builtin::builtin;
use sacm_core::model::dh::{model_from_dh, DhConvention, DhLink};
use sacm_core::model::{Model, Payload};
use sacm_core::spatial::Se3;
use std::f64::consts::FRAC_PI_2;

/// Largest difference between the kernels and the generic recursions, relative to the
/// largest entry (at least 1), over 200 random states: (forward dynamics, by both traced
/// methods, RNEA); forward kinematics (every body's pose in its parent and in the world) and
/// the tip position are asserted within 1e-14.
fn compare(model: &Model, seed: u64) -> (f64, f64) {
    let mut aba_kernel = model.clone();
    aba_kernel.set_generated_forward(GeneratedForward::Aba);
    let (fd_aba, _) = compare_with(&aba_kernel, seed);
    let mut crba_kernel = model.clone();
    crba_kernel.set_generated_forward(GeneratedForward::Crba);
    let (fd_crba, id) = compare_with(&crba_kernel, seed);
    (fd_aba.max(fd_crba), id)
}

fn compare_with(model: &Model, seed: u64) -> (f64, f64) {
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
        let tip = model.tip_frame();
        let p = frame_position_at(model, &mut kin, &st.q, tip).unwrap();
        let p_generic = frame_position(&generic, &kin_generic, tip);
        let d = (p - p_generic).abs().max();
        assert!(d < 1e-14, "{}: tip position differs by {d:e}", model.name());
        // Two configurations at once (the state's accelerations serve as a second one).
        let [pa, pb] = frame_positions_at(model, &mut kin, &st.q, &st.qdd, tip).unwrap();
        forward_kinematics(&generic, &mut kin_generic, &st.qdd).unwrap();
        let d = (pa - p_generic).abs().max().max(
            (pb - frame_position(&generic, &kin_generic, tip))
                .abs()
                .max(),
        );
        assert!(d < 1e-14, "{}: tip pair differs by {d:e}", model.name());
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
        // The thesis arm's point-mass links are symmetric about their x-y planes.
        assert_eq!(
            model.generated_symmetric_variant(),
            kernel == "thesis_arm",
            "{name}"
        );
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
        assert!(!model.generated_symmetric_variant(), "trial {trial}");
        let (fd, id) = compare(&model, 100 + trial);
        assert!(
            fd < 1e-12 && id < 1e-12,
            "trial {trial}: differ by {fd:e} (aba), {id:e} (rnea)"
        );
    }
}

type Change = dyn Fn(&mut Model, &mut rand_chacha::ChaCha8Rng);

/// The kernels read the parameter-only terms they hoisted from the model: every method that
/// changes inertias, armature or gravity must refresh them (a stale term would show here as a
/// difference from the generic recursions, which read the parameters themselves).
#[test]
fn hoisted_kernel_terms_follow_every_parameter_change() {
    let mut r = rng(11);
    let mut model = builtin("thesis-arm").unwrap();
    let changes: [(&str, &Change); 7] = [
        ("attach_payload", &|m, _| {
            m.attach_payload(Payload::thesis("load", 2, 30.0, 0.05, 0.3))
                .unwrap();
        }),
        ("set_armature", &|m, r| {
            m.set_armature(2, r.random_range(0.1..0.5)).unwrap()
        }),
        ("set_gravity", &|m, _| {
            m.set_gravity(Vector3::new(0.0, 0.0, -3.7)).unwrap()
        }),
        ("set_parameters", &|m, _| {
            // Body 3's ten parameters scaled by 1.5 (a physical inertia stays physical).
            let mut pi = m.parameters();
            pi[20..30].iter_mut().for_each(|p| *p *= 1.5);
            m.set_parameters(&pi).unwrap();
        }),
        ("detach_payload", &|m, _| {
            m.detach_payload("load").unwrap();
        }),
        ("set_body_inertia", &|m, r| {
            m.set_body_inertia(1, random_inertia(r)).unwrap()
        }),
        ("set_body_parameters_unchecked", &|m, r| {
            let p = random_inertia(r).parameters();
            m.set_body_parameters_unchecked(2, &p);
        }),
    ];
    let (fd, id) = compare(&model, 50);
    assert!(fd < 1e-12 && id < 1e-12, "before any change");
    // The thesis payload (a point mass in link 3's x-y plane) keeps the symmetric variant, and
    // so do the changes after it; a general inertia on link 2 leaves it for the full kernel.
    let symmetric = [true, true, true, true, true, false, false];
    for (k, (what, change)) in changes.iter().enumerate() {
        change(&mut model, &mut r);
        assert_eq!(
            model.generated_symmetric_variant(),
            symmetric[k],
            "after {what}"
        );
        let (fd, id) = compare(&model, 51 + k as u64);
        assert!(
            fd < 1e-12 && id < 1e-12,
            "after {what}: differ by {fd:e} (forward), {id:e} (rnea)"
        );
    }
}

/// An adaptive law writes its estimates into its model through `Parameterization::apply`,
/// which sets every estimated body and refreshes the kernel terms once after the last: the
/// kernels must then agree with the generic recursions (here every body of the PUMA 560
/// changes at once).
#[test]
fn hoisted_kernel_terms_follow_an_estimate_of_every_body() {
    let mut model = builtin("puma560").unwrap();
    let par =
        Parameterization::new(&model, &Unknowns::AllBodies, FrictionColumns::default()).unwrap();
    let mut theta = vec![0.0; par.count()];
    par.theta_of(&model, &mut theta);
    for (i, t) in theta.iter_mut().enumerate() {
        *t *= 1.0 + 0.01 * (i % 7) as f64;
    }
    par.apply(&theta, &mut model);
    let mut back = vec![0.0; par.count()];
    par.theta_of(&model, &mut back);
    assert_ne!(back, vec![0.0; par.count()]);
    let (fd, id) = compare(&model, 70);
    assert!(
        fd < 1e-12 && id < 1e-12,
        "after apply: differ by {fd:e} (forward), {id:e} (rnea)"
    );
}

#[test]
fn generated_kernel_reports_a_singular_joint_as_aba_does() {
    for method in [GeneratedForward::Crba, GeneratedForward::Aba] {
        singular_joint_reported_as_aba_does(method);
    }
}

fn singular_joint_reported_as_aba_does(method: GeneratedForward) {
    let mut model = builtin("thesis-arm").unwrap();
    model.set_generated_forward(method);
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
            assert_eq!(ja, jg, "{method:?}");
            assert_eq!(*value, 0.0, "{method:?}");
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
