//! The thesis arm: closed forms (ERRATA) against the general algorithms, inverse kinematics,
//! payloads, and base-parameter counts.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sacm_core::dynamics::thesis_closed_form::{self as cf, ClosedFormParams};
use sacm_core::dynamics::thesis_kinematics::{Elbow, IkError, Shoulder, ThesisGeometry};
use sacm_core::dynamics::*;
use sacm_core::model::builtin::{builtin, thesis_arm, G, SET_4_79, SET_4_81, SET_5_40};
use sacm_core::model::{Payload, PARAMS_PER_BODY};

fn states(seed: u64, count: usize) -> Vec<([f64; 3], [f64; 3], [f64; 3])> {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let q3 = r.random_range(0.2..2.5) * if r.random_range(0..2) == 0 { 1.0 } else { -1.0 };
            let q = [r.random_range(-3.1..3.1), r.random_range(-1.2..1.2), q3];
            let qd = [
                r.random_range(-2.0..2.0),
                r.random_range(-2.0..2.0),
                r.random_range(-2.0..2.0),
            ];
            let qdd = [
                r.random_range(-5.0..5.0),
                r.random_range(-5.0..5.0),
                r.random_range(-5.0..5.0),
            ];
            (q, qd, qdd)
        })
        .collect()
}

#[test]
fn closed_form_agrees_with_general_algorithms_to_1e12() {
    for set in [SET_4_79, SET_4_81, SET_5_40] {
        let model = thesis_arm("t", &set).unwrap();
        let p = ClosedFormParams::from_set(&set, G);
        let mut ws = Workspace::new(&model);
        let mut m = DMatrix::zeros(3, 3);
        for (q, qd, qdd) in states(7, 200) {
            crba(&model, &mut ws.crba, &q, &mut m).unwrap();
            let h = cf::mass_matrix(&p, &q);
            let mut tau = [0.0; 3];
            rnea(&model, &mut ws.rnea, &q, &qd, &qdd, &mut tau).unwrap();
            let t = cf::torque(&p, &q, &qd, &qdd);
            let mut g = [0.0; 3];
            gravity_torque(&model, &mut ws.rnea, &q, &mut g).unwrap();
            let gc = cf::gravity(&p, &q);
            let sc = tau.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            for i in 0..3 {
                assert!(
                    (tau[i] - t[i]).abs() < 1e-12 * sc,
                    "tau {i}: {} vs {}",
                    tau[i],
                    t[i]
                );
                assert!((g[i] - gc[i]).abs() < 1e-12 * sc);
                for j in 0..3 {
                    assert!(
                        (m[(i, j)] - h[(i, j)]).abs() < 1e-12 * h.abs().max(),
                        "H{i}{j}"
                    );
                }
            }
            let (k, pe) = cf::energies(&p, &q, &qd);
            let k2 = kinetic_energy(&model, &mut ws.rnea, &q, &qd).unwrap();
            let p2 = potential_energy(&model, &mut ws.kinematics, &q).unwrap();
            assert!((k - k2).abs() < 1e-12 * k.abs().max(1.0));
            assert!((pe - p2).abs() < 1e-12 * pe.abs().max(1.0));
            // Eq. 5.7: E = V rho.
            let v = cf::energy_regressor(set.a2, G, &q, &qd);
            let rho = cf::energy_parameters(&p);
            let e = v.iter().zip(&rho).map(|(a, b)| a * b).sum::<f64>();
            assert!(
                (e - (k + pe)).abs() < 1e-12 * (k + pe).abs().max(1.0),
                "Eq. 5.7: {e} vs {}",
                k + pe
            );
        }
    }
}

#[test]
fn misaligned_payload_matches_the_closed_form_of_eqs_4_41_to_4_49() {
    // Link 3 massless, the payload carries all of it: m at e, misaligned by delta.
    let mut set = SET_5_40;
    set.m3 = 0.0;
    let mut model = thesis_arm("t", &set).unwrap();
    let (m, e, delta) = (12.5, 0.31, 0.4);
    model
        .attach_payload(Payload::thesis("load", 2, m, e, delta))
        .unwrap();
    let p = ClosedFormParams {
        m2: set.m2,
        e2: set.e2,
        a2: set.a2,
        m,
        e,
        delta,
        g: G,
    };
    let mut ws = Workspace::new(&model);
    for (q, qd, qdd) in states(11, 100) {
        let mut tau = [0.0; 3];
        rnea(&model, &mut ws.rnea, &q, &qd, &qdd, &mut tau).unwrap();
        let t = cf::torque(&p, &q, &qd, &qdd);
        for i in 0..3 {
            assert!((tau[i] - t[i]).abs() < 1e-12 * t.abs().max().max(1.0));
        }
    }
    // ERRATA: first moments (P5, P6) = (m e cos delta, m e sin delta), second moments
    // m x^2 = P2, m y^2 = P3, 2 m x y = P4 appear in the standard form of link 3.
    let pi = model.parameters();
    let b3 = &pi[2 * PARAMS_PER_BODY..3 * PARAMS_PER_BODY];
    let (x, y) = (e * delta.cos(), e * delta.sin());
    assert!((b3[0] - m).abs() < 1e-15);
    assert!((b3[1] - m * x).abs() < 1e-14 && (b3[2] - m * y).abs() < 1e-14);
    // Inertia about the origin of a point mass: I_xx = m y^2, I_yy = m x^2, I_xy = -m x y.
    assert!(
        (b3[4] - m * y * y).abs() < 1e-14
            && (b3[6] - m * x * x).abs() < 1e-14
            && (b3[5] + m * x * y).abs() < 1e-14
    );
    // Dropping the payload leaves a massless last link.
    model.detach_payload("load").unwrap();
    assert_eq!(model.inertia(2).mass, 0.0);
}

#[test]
fn forward_kinematics_matches_eq_4_3_and_inverse_kinematics_inverts_it() {
    let model = builtin("thesis-arm").unwrap();
    let geo = ThesisGeometry::new(SET_4_79.a2, SET_4_79.a3);
    let mut ws = Workspace::new(&model);
    let mut jac = DMatrix::zeros(6, 3);
    for (q, qd, qdd) in states(5, 300) {
        forward_kinematics(&model, &mut ws.kinematics, &q).unwrap();
        let tip = frame_pose(&model, &ws.kinematics, model.tip_frame()).trans;
        assert!((tip - geo.forward(&q)).norm() < 1e-14);
        frame_jacobian(&model, &ws.kinematics, model.tip_frame(), &mut jac).unwrap();
        let v = jac.fixed_rows::<3>(0) * DVector::from_column_slice(&qd);
        assert!((Vector3::new(v[0], v[1], v[2]) - geo.forward_velocity(&q, &qd)).norm() < 1e-13);
        // The branch of q: shoulder front when the reach is positive, elbow up when theta3 < 0.
        let r = geo.a2 * q[1].cos() + geo.a3 * (q[1] + q[2]).cos();
        let shoulder = if r >= 0.0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        };
        let elbow = if (q[2] < 0.0) == (r >= 0.0) {
            Elbow::Up
        } else {
            Elbow::Down
        };
        let back = geo.inverse(&tip, shoulder, elbow).unwrap();
        let qw = [
            sacm_core::dynamics::thesis_kinematics::wrap(q[0]),
            q[1],
            q[2],
        ];
        let ok = (0..3)
            .all(|k| sacm_core::dynamics::thesis_kinematics::wrap(back[k] - qw[k]).abs() < 1e-9);
        let near = geo.inverse_nearest(&tip, &q).unwrap();
        assert!(
            (0..3).all(|k| (near[k] - q[k]).abs() < 1e-9),
            "nearest branch {near:?} vs {q:?}"
        );
        assert!(
            ok || (geo.forward(&back) - tip).norm() < 1e-12,
            "IK {back:?} vs {q:?}"
        );
        // Velocity and acceleration IK invert the forward maps.
        let pd = geo.forward_velocity(&q, &qd);
        let qd2 = geo.inverse_velocity(&q, &pd).unwrap();
        assert!(
            (0..3).all(|k| (qd2[k] - qd[k]).abs() < 1e-9),
            "{qd2:?} vs {qd:?}"
        );
        // Tip acceleration by central differences of the tip velocity along the motion.
        let h = 1e-5;
        let step = |s: f64| {
            let qs = [
                q[0] + s * qd[0] + 0.5 * s * s * qdd[0],
                q[1] + s * qd[1] + 0.5 * s * s * qdd[1],
                q[2] + s * qd[2] + 0.5 * s * s * qdd[2],
            ];
            let qds = [qd[0] + s * qdd[0], qd[1] + s * qdd[1], qd[2] + s * qdd[2]];
            geo.forward_velocity(&qs, &qds)
        };
        let pdd = (step(h) - step(-h)) / (2.0 * h);
        let qdd2 = geo.inverse_acceleration(&q, &qd, &pdd).unwrap();
        assert!(
            (0..3).all(|k| (qdd2[k] - qdd[k]).abs() < 1e-5),
            "{qdd2:?} vs {qdd:?}"
        );
    }
}

#[test]
fn inverse_kinematics_reports_unreachable_and_singular_targets() {
    let geo = ThesisGeometry::new(1.0, 0.6);
    let far = geo
        .inverse(&Vector3::new(2.0, 0.0, 0.5), Shoulder::Front, Elbow::Up)
        .unwrap_err();
    assert!(matches!(far, IkError::Unreachable { .. }), "{far}");
    assert!(far.to_string().contains("out of reach"));
    let near = geo
        .inverse(&Vector3::new(0.3, 0.0, 0.0), Shoulder::Front, Elbow::Up)
        .unwrap_err();
    assert!(matches!(near, IkError::Unreachable { .. }));
    let axis = geo
        .inverse(&Vector3::new(0.0, 0.0, 1.2), Shoulder::Front, Elbow::Up)
        .unwrap_err();
    assert!(matches!(axis, IkError::Singular { .. }), "{axis}");
    let stretched = geo
        .inverse_velocity(&[0.0, 0.3, 0.0], &Vector3::new(0.1, 0.0, 0.0))
        .unwrap_err();
    assert!(stretched.to_string().contains("stretched"), "{stretched}");
}

/// Rank of the stacked regressor by SVD (an independent computation from the pivoted QR),
/// with a clear gap between the retained and the dropped singular values.
fn svd_rank(model: &sacm_core::Model, cols: &[usize], samples: usize, seed: u64) -> usize {
    let n = model.dof();
    let mut r = ChaCha8Rng::seed_from_u64(seed + 99);
    let mut ws = Workspace::new(model);
    let mut y = DMatrix::zeros(n, model.n_parameters());
    let mut w = DMatrix::zeros(samples * n, cols.len());
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for s in 0..samples {
        base_parameters::random_state(model, &mut r, &mut q, &mut qd, &mut qdd);
        joint_torque_regressor(model, &mut ws.regressor, &q, &qd, &qdd, &mut y).unwrap();
        for (k, &c) in cols.iter().enumerate() {
            for i in 0..n {
                w[(s * n + i, k)] = y[(i, c)];
            }
        }
    }
    let sv = w.singular_values();
    let top = sv.max();
    let rank = sv.iter().filter(|&&x| x > 1e-8 * top).count();
    let kept = sv
        .iter()
        .filter(|&&x| x > 1e-8 * top)
        .fold(f64::INFINITY, |a, &x| a.min(x));
    let dropped = sv
        .iter()
        .filter(|&&x| x <= 1e-8 * top)
        .fold(0.0f64, |a, &x| a.max(x));
    assert!(
        kept > 1e3 * dropped.max(1e-300) || dropped == 0.0 || kept / top > 1e-6,
        "no clear rank gap: {sv:?}"
    );
    rank
}

#[test]
fn base_parameter_counts_for_the_thesis_arm_and_the_puma560() {
    let tol = base_parameters::DEFAULT_TOLERANCE;
    // Thesis arm, last body unknown (its 10 parameters), the rest known a priori.
    let model = builtin("thesis-arm").unwrap();
    let cols: Vec<usize> = (20..30).collect();
    let b = BaseParameters::compute(&model, Some(&cols), 60, 1, tol).unwrap();
    println!(
        "thesis arm, last body unknown: {} base parameters: {:?}",
        b.count(),
        b.independent
    );
    assert_eq!(b.count(), svd_rank(&model, &cols, 60, 1));
    let all: Vec<usize> = (0..30).collect();
    let ba = BaseParameters::compute(&model, None, 60, 1, tol).unwrap();
    println!(
        "thesis arm, all bodies unknown: {} base parameters",
        ba.count()
    );
    assert_eq!(ba.count(), svd_rank(&model, &all, 60, 1));
    let puma = builtin("puma560").unwrap();
    let bp = BaseParameters::compute(&puma, None, 80, 1, tol).unwrap();
    println!(
        "puma560, all bodies unknown: {} base parameters",
        bp.count()
    );
    assert_eq!(
        bp.count(),
        svd_rank(&puma, &(0..60).collect::<Vec<_>>(), 80, 1)
    );
    // Literature count for a 6R arm of the PUMA's geometry (Khalil & Dombre): 36.
    assert_eq!(bp.count(), 36);
}
