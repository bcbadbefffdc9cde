//! Identities between our own algorithms, on random trees and random states.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{random_state, random_tree, scale};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use sacm_core::dynamics::energy::power;
use sacm_core::dynamics::kinematics::tip_position;
use sacm_core::dynamics::rnea::velocity_torque;
use sacm_core::dynamics::*;

fn mat(n: usize, m: usize) -> DMatrix<f64> {
    DMatrix::zeros(n, m)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn rnea_equals_mass_matrix_coriolis_and_gravity(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut tau = vec![0.0; n];
        rnea(&model, &mut ws.rnea, &s.q, &s.qd, &s.qdd, &mut tau).unwrap();
        let mut m = mat(n, n);
        crba(&model, &mut ws.crba, &s.q, &mut m).unwrap();
        let mut c = mat(n, n);
        coriolis_matrix(&model, &mut ws.coriolis, &s.q, &s.qd, &mut c).unwrap();
        let mut g = vec![0.0; n];
        gravity_torque(&model, &mut ws.rnea, &s.q, &mut g).unwrap();
        let mut nle = vec![0.0; n];
        nonlinear_effects(&model, &mut ws.rnea, &s.q, &s.qd, &mut nle).unwrap();
        let rhs = &m * DVector::from_column_slice(&s.qdd) + &c * DVector::from_column_slice(&s.qd) + DVector::from_column_slice(&g);
        let sc = scale(&tau);
        for i in 0..n {
            prop_assert!((tau[i] - rhs[i]).abs() < 1e-11 * sc, "tau {} vs {}", tau[i], rhs[i]);
            let cq = (&c * DVector::from_column_slice(&s.qd))[i] + g[i];
            prop_assert!((nle[i] - cq).abs() < 1e-11 * sc);
        }
    }

    #[test]
    fn aba_inverts_rnea(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut qdd = vec![0.0; n];
        aba(&model, &mut ws.aba, &s.q, &s.qd, &s.tau, &mut qdd).unwrap();
        let mut tau = vec![0.0; n];
        rnea(&model, &mut ws.rnea, &s.q, &s.qd, &qdd, &mut tau).unwrap();
        // The error in qdd is bounded by cond(M) eps; compare torques.
        let sc = scale(&s.tau).max(scale(&tau));
        for i in 0..n {
            prop_assert!((tau[i] - s.tau[i]).abs() < 1e-9 * sc, "joint {i}: {} vs {}", tau[i], s.tau[i]);
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut m = mat(n, n);
        crba(&model, &mut ws.crba, &s.q, &mut m).unwrap();
        prop_assert!((&m - m.transpose()).abs().max() == 0.0);
        prop_assert!(m.clone().cholesky().is_some());
    }

    #[test]
    fn mdot_minus_two_c_is_skew(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let h = 1e-6;
        let shifted = |sign: f64| s.q.iter().zip(&s.qd).map(|(q, v)| q + sign * h * v).collect::<Vec<_>>();
        let (mut mp, mut mm) = (mat(n, n), mat(n, n));
        crba(&model, &mut ws.crba, &shifted(1.0), &mut mp).unwrap();
        crba(&model, &mut ws.crba, &shifted(-1.0), &mut mm).unwrap();
        let mdot = (mp - mm) / (2.0 * h);
        let mut c = mat(n, n);
        coriolis_matrix(&model, &mut ws.coriolis, &s.q, &s.qd, &mut c).unwrap();
        let k = &mdot - 2.0 * &c;
        let sk = (&k + k.transpose()).abs().max();
        prop_assert!(sk < 1e-6 * mdot.abs().max().max(1.0), "asymmetry {sk}");
    }

    #[test]
    fn regressor_times_parameters_is_rnea(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut y = mat(n, 10 * n);
        joint_torque_regressor(&model, &mut ws.regressor, &s.q, &s.qd, &s.qdd, &mut y).unwrap();
        // The armature is not an inertial parameter: tau = Y pi + armature . qdd.
        let mut tau_y = (&y * DVector::from_vec(model.parameters())).as_slice().to_vec();
        model.add_armature_times(&s.qdd, &mut tau_y);
        let mut tau = vec![0.0; n];
        rnea(&model, &mut ws.rnea, &s.q, &s.qd, &s.qdd, &mut tau).unwrap();
        let sc = scale(&tau);
        for i in 0..n {
            prop_assert!((tau[i] - tau_y[i]).abs() < 1e-11 * sc);
        }
    }

    #[test]
    fn energy_regressor_gives_energies(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let (mut hk, mut hp) = (vec![0.0; 10 * n], vec![0.0; 10 * n]);
        energy_regressor(&model, &mut ws.kinematics, &mut ws.rnea, &s.q, &s.qd, &mut hk, &mut hp).unwrap();
        let pi = model.parameters();
        let dot = |a: &[f64]| a.iter().zip(&pi).map(|(x, y)| x * y).sum::<f64>();
        let k = kinetic_energy(&model, &mut ws.rnea, &s.q, &s.qd).unwrap();
        let p = potential_energy(&model, &mut ws.kinematics, &s.q).unwrap();
        let mut m = mat(n, n);
        crba(&model, &mut ws.crba, &s.q, &mut m).unwrap();
        let qd = DVector::from_column_slice(&s.qd);
        let k_m = 0.5 * qd.dot(&(&m * &qd));
        // The rotors' energy is the known part outside h . pi.
        prop_assert!((dot(&hk) + model.armature_energy(&s.qd) - k).abs() < 1e-11 * k.abs().max(1.0));
        prop_assert!((k_m - k).abs() < 1e-11 * k.abs().max(1.0));
        prop_assert!((dot(&hp) - p).abs() < 1e-11 * p.abs().max(1.0));
    }

    #[test]
    fn jacobian_matches_finite_differences_of_forward_kinematics(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        forward_kinematics(&model, &mut ws.kinematics, &s.q).unwrap();
        let tip = model.tip_frame();
        let mut j = mat(6, n);
        frame_jacobian(&model, &ws.kinematics, tip, &mut j).unwrap();
        let r0 = frame_pose(&model, &ws.kinematics, tip).rot;
        let h = 1e-6;
        for k in 0..n {
            let mut qp = s.q.clone();
            let mut qm = s.q.clone();
            qp[k] += h;
            qm[k] -= h;
            forward_kinematics(&model, &mut ws.kinematics, &qp).unwrap();
            let xp = frame_pose(&model, &ws.kinematics, tip);
            forward_kinematics(&model, &mut ws.kinematics, &qm).unwrap();
            let xm = frame_pose(&model, &ws.kinematics, tip);
            let dp = (xp.trans - xm.trans) / (2.0 * h);
            let dr = (xp.rot - xm.rot) / (2.0 * h) * r0.transpose();
            let w = nalgebra::Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
            for r in 0..3 {
                prop_assert!((dp[r] - j[(r, k)]).abs() < 1e-7, "linear {r},{k}: {} vs {}", dp[r], j[(r, k)]);
                prop_assert!((w[r] - j[(3 + r, k)]).abs() < 1e-7, "angular {r},{k}: {} vs {}", w[r], j[(3 + r, k)]);
            }
        }
    }

    #[test]
    fn base_parameter_regressor_reproduces_torque(seed in 0u64..100_000, n in 1usize..7) {
        let model = random_tree(seed, n);
        let base = BaseParameters::compute(&model, None, 40, seed, base_parameters::DEFAULT_TOLERANCE).unwrap();
        prop_assert!(base.count() <= model.n_parameters());
        let mut pib = vec![0.0; base.count()];
        base.to_base(&model.parameters(), &mut pib);
        let mut ws = Workspace::new(&model);
        let mut y = mat(n, 10 * n);
        let mut yb = mat(n, base.count());
        for k in 0..5u64 {
            let s = random_state(seed.wrapping_add(1000 + k), n);
            joint_torque_regressor(&model, &mut ws.regressor, &s.q, &s.qd, &s.qdd, &mut y).unwrap();
            base.base_regressor(&y, &mut yb);
            let mut tb = (&yb * DVector::from_column_slice(&pib)).as_slice().to_vec();
            model.add_armature_times(&s.qdd, &mut tb);
            let mut tau = vec![0.0; n];
            rnea(&model, &mut ws.rnea, &s.q, &s.qd, &s.qdd, &mut tau).unwrap();
            let sc = scale(&tau);
            for i in 0..n {
                prop_assert!((tb[i] - tau[i]).abs() < 1e-8 * sc, "{} vs {}", tb[i], tau[i]);
            }
        }
    }
}

/// Integrates a driven motion with RK4 and checks that the energy gained equals the work done
/// by the joint torques (`dE/dt = tau . qd`), to the integrator's accuracy.
#[test]
fn energy_rate_equals_joint_power_along_a_driven_motion() {
    for seed in [3u64, 17, 29] {
        let n = 5;
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let torque = |t: f64, out: &mut [f64]| {
            for (i, o) in out.iter_mut().enumerate() {
                *o = 2.0 * ((1.0 + i as f64) * t).sin();
            }
        };
        let energy = |ws: &mut Workspace, q: &[f64], qd: &[f64]| {
            kinetic_energy(&model, &mut ws.rnea, q, qd).unwrap()
                + potential_energy(&model, &mut ws.kinematics, q).unwrap()
        };
        let f = |ws: &mut Workspace,
                 t: f64,
                 q: &[f64],
                 qd: &[f64],
                 dq: &mut [f64],
                 dqd: &mut [f64],
                 p: &mut f64| {
            let mut tau = vec![0.0; n];
            torque(t, &mut tau);
            aba(&model, &mut ws.aba, q, qd, &tau, dqd).unwrap();
            dq.copy_from_slice(qd);
            *p = power(&tau, qd);
        };
        let (mut q, mut qd) = (s.q.clone(), vec![0.0; n]);
        let e0 = energy(&mut ws, &q, &qd);
        let (dt, steps) = (1e-4, 5000);
        let mut work = 0.0;
        let mut t = 0.0;
        for _ in 0..steps {
            let mut kq = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            let mut kv = kq.clone();
            let mut kp = [0.0; 4];
            let stage = |q0: &[f64], k: &[f64], h: f64| {
                q0.iter().zip(k).map(|(a, b)| a + h * b).collect::<Vec<_>>()
            };
            f(&mut ws, t, &q, &qd, &mut kq[0], &mut kv[0], &mut kp[0]);
            let (q1, v1) = (stage(&q, &kq[0], dt / 2.0), stage(&qd, &kv[0], dt / 2.0));
            f(
                &mut ws,
                t + dt / 2.0,
                &q1,
                &v1,
                &mut kq[1],
                &mut kv[1],
                &mut kp[1],
            );
            let (q2, v2) = (stage(&q, &kq[1], dt / 2.0), stage(&qd, &kv[1], dt / 2.0));
            f(
                &mut ws,
                t + dt / 2.0,
                &q2,
                &v2,
                &mut kq[2],
                &mut kv[2],
                &mut kp[2],
            );
            let (q3, v3) = (stage(&q, &kq[2], dt), stage(&qd, &kv[2], dt));
            f(
                &mut ws,
                t + dt,
                &q3,
                &v3,
                &mut kq[3],
                &mut kv[3],
                &mut kp[3],
            );
            for i in 0..n {
                q[i] += dt / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
                qd[i] += dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
            }
            work += dt / 6.0 * (kp[0] + 2.0 * kp[1] + 2.0 * kp[2] + kp[3]);
            t += dt;
        }
        let e1 = energy(&mut ws, &q, &qd);
        let moved: f64 = q.iter().zip(&s.q).map(|(a, b)| (a - b).abs()).sum();
        assert!(
            moved > 0.1,
            "the motion must be substantial (moved {moved})"
        );
        assert!(
            ((e1 - e0) - work).abs() < 1e-7 * work.abs().max(1.0),
            "seed {seed}: dE {} vs work {work}",
            e1 - e0
        );
    }
}

#[test]
fn velocity_torque_and_tip_position_agree_with_their_definitions() {
    let model = random_tree(5, 6);
    let s = random_state(5, 6);
    let mut ws = Workspace::new(&model);
    let mut cq = vec![0.0; 6];
    velocity_torque(&model, &mut ws.rnea, &s.q, &s.qd, &mut cq).unwrap();
    let mut c = mat(6, 6);
    coriolis_matrix(&model, &mut ws.coriolis, &s.q, &s.qd, &mut c).unwrap();
    let cqd = &c * DVector::from_column_slice(&s.qd);
    for i in 0..6 {
        assert!((cq[i] - cqd[i]).abs() < 1e-11 * scale(&cq));
    }
    let p = tip_position(&model, &mut ws.kinematics, &s.q).unwrap();
    let x = frame_pose(&model, &ws.kinematics, model.tip_frame());
    assert_eq!(p, x.trans);
}

#[test]
fn wrong_sizes_are_reported_not_panicked() {
    let model = random_tree(1, 3);
    let mut ws = Workspace::new(&model);
    let mut tau = vec![0.0; 3];
    let err = rnea(
        &model,
        &mut ws.rnea,
        &[0.0; 2],
        &[0.0; 3],
        &[0.0; 3],
        &mut tau,
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("q has size 2, expected 3"),
        "{err}"
    );
    let mut m = mat(2, 3);
    assert!(crba(&model, &mut ws.crba, &[0.0; 3], &mut m)
        .unwrap_err()
        .to_string()
        .contains("2x3"));
    let other = random_tree(2, 4);
    assert!(rnea(
        &other,
        &mut ws.rnea,
        &[0.0; 4],
        &[0.0; 4],
        &[0.0; 4],
        &mut [0.0; 4]
    )
    .is_err());
}
