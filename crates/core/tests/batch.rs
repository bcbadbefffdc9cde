//! The batched calls (four states per SIMD register) against the single-state recursions:
//! the same code per lane, so the same bits, on random trees (general axes and placements,
//! prismatic joints, branches in and out of depth-first order, armatures) and the built-in
//! arms; every batch size (tails of 1-3 states included); errors name what is wrong.

mod common;

use common::{random_state, random_tree};
use nalgebra::DMatrix;
use sacm_core::dynamics::*;
use sacm_core::model::builtin::builtin;
use sacm_core::model::{Inertia, JointKind, JointSpec, Model, ModelBuilder, BASE};
use sacm_core::spatial::Se3;

fn models() -> Vec<Model> {
    let mut v: Vec<Model> = (0..12)
        .map(|s| random_tree(100 + s, 1 + s as usize % 9))
        .collect();
    for name in ["thesis-arm", "puma560"] {
        let mut m = builtin(name).unwrap();
        // The single-state calls would run the generated kernels; the batch runs the
        // recursions.
        m.set_generated_kernels(false);
        v.push(m);
    }
    v
}

struct Batch {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

fn batch(model: &Model, count: usize, seed: u64) -> Batch {
    let n = model.dof();
    let mut b = Batch {
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for k in 0..count {
        let s = random_state(seed * 1000 + k as u64, n);
        b.q.extend(&s.q);
        b.qd.extend(&s.qd);
        b.qdd.extend(&s.qdd);
        b.tau.extend(&s.tau);
    }
    b
}

#[test]
fn batched_rnea_aba_and_regressor_equal_the_single_state_calls_bit_for_bit() {
    for model in models() {
        let n = model.dof();
        let mut ws = Workspace::new(&model);
        let mut bws = BatchWs::new(&model);
        for count in [1, 3, 4, 5, 8, 11] {
            let b = batch(&model, count, count as u64);
            let mut tau = vec![f64::NAN; count * n];
            rnea_batch(&model, &mut bws, &b.q, &b.qd, &b.qdd, &mut tau).unwrap();
            let mut qdd = vec![f64::NAN; count * n];
            aba_batch(&model, &mut bws, &b.q, &b.qd, &b.tau, &mut qdd).unwrap();
            let block = n * 10 * n;
            let mut y = vec![f64::NAN; count * block];
            regressor_batch(&model, &mut bws, &b.q, &b.qd, &b.qdd, &mut y).unwrap();
            let mut one = vec![0.0; n];
            let mut ym = DMatrix::zeros(n, 10 * n);
            for k in 0..count {
                let s = k * n..(k + 1) * n;
                let (q, qd, a) = (&b.q[s.clone()], &b.qd[s.clone()], &b.qdd[s.clone()]);
                rnea(&model, &mut ws.rnea, q, qd, a, &mut one).unwrap();
                assert_eq!(
                    one,
                    tau[s.clone()],
                    "{} rnea state {k} of {count}",
                    model.name()
                );
                aba(&model, &mut ws.aba, q, qd, &b.tau[s.clone()], &mut one).unwrap();
                assert_eq!(
                    one,
                    qdd[s.clone()],
                    "{} aba state {k} of {count}",
                    model.name()
                );
                joint_torque_regressor(&model, &mut ws.regressor, q, qd, a, &mut ym).unwrap();
                assert_eq!(
                    ym.as_slice(),
                    &y[k * block..(k + 1) * block],
                    "{} regressor state {k} of {count}",
                    model.name()
                );
            }
        }
    }
}

#[test]
fn an_empty_batch_is_no_work_and_wrong_sizes_name_the_input() {
    let model = builtin("puma560").unwrap();
    let mut bws = BatchWs::new(&model);
    let mut out: Vec<f64> = vec![];
    rnea_batch(&model, &mut bws, &[], &[], &[], &mut out).unwrap();
    let b = batch(&model, 3, 1);
    let mut tau = vec![0.0; 3 * 6];
    let e = rnea_batch(&model, &mut bws, &b.q, &b.qd[..12], &b.qdd, &mut tau).unwrap_err();
    assert!(
        e.to_string().contains("qd") && e.to_string().contains("3 states x 6 joints"),
        "{e}"
    );
    let e = aba_batch(&model, &mut bws, &b.q, &b.qd, &b.tau, &mut tau[..6]).unwrap_err();
    assert!(e.to_string().starts_with("qdd has size 6"), "{e}");
    let mut y = vec![0.0; 5];
    let e = regressor_batch(&model, &mut bws, &b.q, &b.qd, &b.qdd, &mut y).unwrap_err();
    assert!(e.to_string().contains("regressor"), "{e}");
    let other = builtin("thesis-arm").unwrap();
    let e = rnea_batch(
        &other,
        &mut bws,
        &b.q[..9],
        &b.qd[..9],
        &b.qdd[..9],
        &mut tau[..9],
    );
    assert!(
        matches!(
            e,
            Err(DynError::Workspace {
                got: 6,
                expected: 3
            })
        ),
        "{e:?}"
    );
}

#[test]
fn a_singular_joint_in_a_batch_is_reported_with_its_state() {
    // The second body is massless and its joint has no rotor: D = 0 in every state.
    let mut b = ModelBuilder::new("singular");
    let body = Inertia::from_mass_com_inertia(
        1.0,
        nalgebra::Vector3::new(0.1, 0.0, 0.0),
        nalgebra::Matrix3::identity() * 0.01,
    );
    let z = nalgebra::Vector3::z();
    b.add_joint(JointSpec::new(
        "j0",
        JointKind::Revolute,
        BASE,
        Se3::identity(),
        z,
        body,
    ));
    b.add_joint(JointSpec::new(
        "j1",
        JointKind::Revolute,
        0,
        Se3::identity(),
        z,
        Inertia::zero(),
    ));
    let model = b.build().unwrap();
    let mut bws = BatchWs::new(&model);
    let s = batch(&model, 6, 2);
    let mut qdd = vec![0.0; 12];
    let e = aba_batch(&model, &mut bws, &s.q, &s.qd, &s.tau, &mut qdd).unwrap_err();
    match e {
        DynError::SingularState {
            state,
            joint,
            value,
        } => {
            assert_eq!((state, joint.as_str(), value), (0, "j1", 0.0));
        }
        e => panic!("expected a singular state, got {e:?}"),
    }
}
