//! Slotine-Li and momentum regressors against the mass matrix, the Coriolis matrix, gravity,
//! the kinetic energy and Newton-Euler, on random trees (revolute, prismatic, general axes).
//!
//! Exact identities are checked to `1e-10` relative to the size of the terms summed (the two
//! sides are different orderings of O(n) floating-point sums, so they agree to ~1e-14).
//!
//! Finite differences are central with step `H = 1e-5`: the error is
//! `H^2 / 6 |f'''| + eps |f| / H`. Along `q + t qd` every derivative multiplies a
//! configuration-dependent quantity by at most the deepest body's joint rate,
//! `sum |qd_j| <= 2 n = 16` (rad/s, or m/s on prismatic chains of lever arms <~ 1), so
//! `|f'''| <~ 16^3 |f| = 4.1e3 |f|` and the truncation error is `<~ 7e-8 |f|`; the round-off
//! term is `~ 2e-11 |f|`. Differences in `q_j` alone (unit rate) are far smaller. The finite
//! difference checks therefore use `FD_TOL = 1e-6` relative to the size of the differenced
//! quantity, a margin of > 10 over that bound.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{random_state, random_tree, scale};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use sacm_core::dynamics::momentum_regressor::{momentum_regressor_of_bodies, MomentumRegressorWs};
use sacm_core::dynamics::slotine_li_regressor::{slotine_li_regressor_of_bodies, SlotineLiWs};
use sacm_core::dynamics::*;
use sacm_core::model::Model;

const EXACT_TOL: f64 = 1e-10;
const H: f64 = 1e-5;
const FD_TOL: f64 = 1e-6;

fn mat(n: usize, m: usize) -> DMatrix<f64> {
    DMatrix::zeros(n, m)
}

fn col(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

fn vscale(x: &DVector<f64>) -> f64 {
    scale(x.as_slice())
}

/// A second independent random vector pair for the reference velocity and acceleration.
fn reference(seed: u64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let r = random_state(seed ^ 0x5bd1_e995_1234_5678, n);
    (r.qd, r.qdd)
}

fn axpy(x: &[f64], h: f64, d: &[f64]) -> Vec<f64> {
    x.iter().zip(d).map(|(a, b)| a + h * b).collect()
}

fn mass_matrix(model: &Model, ws: &mut Workspace, q: &[f64]) -> DMatrix<f64> {
    let n = model.dof();
    let mut m = mat(n, n);
    crba(model, &mut ws.crba, q, &mut m).unwrap();
    m
}

fn gravity(model: &Model, ws: &mut Workspace, q: &[f64]) -> DVector<f64> {
    let mut g = vec![0.0; model.dof()];
    gravity_torque(model, &mut ws.rnea, q, &mut g).unwrap();
    col(&g)
}

/// `y + armature . x`: the armature's known share, outside `Y pi`.
fn plus_armature(model: &sacm_core::model::Model, x: &[f64], y: DVector<f64>) -> DVector<f64> {
    let mut y = y;
    model.add_armature_times(x, y.as_mut_slice());
    y
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn slotine_li_is_mass_matrix_coriolis_and_gravity(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let (qdr, qddr) = reference(seed, n);
        let mut ws = Workspace::new(&model);
        let mut sl = SlotineLiWs::new(&model);
        let mut y = mat(n, 10 * n);
        slotine_li_regressor(&model, &mut sl, &s.q, &s.qd, &qdr, &qddr, &mut y).unwrap();
        let tau_y = plus_armature(&model, &qddr, &y * DVector::from_vec(model.parameters()));
        let mut tau = vec![0.0; n];
        slotine_li_torque(&model, &mut sl, &s.q, &s.qd, &qdr, &qddr, &mut tau).unwrap();
        let m = mass_matrix(&model, &mut ws, &s.q);
        let mut c = mat(n, n);
        coriolis_matrix(&model, &mut ws.coriolis, &s.q, &s.qd, &mut c).unwrap();
        let (mq, cq, g) = (&m * col(&qddr), &c * col(&qdr), gravity(&model, &mut ws, &s.q));
        let rhs = &mq + &cq + &g;
        let sc = vscale(&mq).max(vscale(&cq)).max(vscale(&g));
        for i in 0..n {
            prop_assert!((tau_y[i] - rhs[i]).abs() < EXACT_TOL * sc, "regressor {i}: {} vs {}", tau_y[i], rhs[i]);
            prop_assert!((tau[i] - rhs[i]).abs() < EXACT_TOL * sc, "torque {i}: {} vs {}", tau[i], rhs[i]);
        }
    }

    #[test]
    fn slotine_li_with_actual_motion_is_the_torque_regressor(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut sl = SlotineLiWs::new(&model);
        let mut y = mat(n, 10 * n);
        slotine_li_regressor(&model, &mut sl, &s.q, &s.qd, &s.qd, &s.qdd, &mut y).unwrap();
        let mut y0 = mat(n, 10 * n);
        joint_torque_regressor(&model, &mut ws.regressor, &s.q, &s.qd, &s.qdd, &mut y0).unwrap();
        let ysc = y0.abs().max().max(1.0);
        let dy = (&y - &y0).abs().max();
        prop_assert!(dy < EXACT_TOL * ysc, "regressors differ by {dy} (scale {ysc})");
        let mut tau = vec![0.0; n];
        slotine_li_torque(&model, &mut sl, &s.q, &s.qd, &s.qd, &s.qdd, &mut tau).unwrap();
        let mut tau0 = vec![0.0; n];
        rnea(&model, &mut ws.rnea, &s.q, &s.qd, &s.qdd, &mut tau0).unwrap();
        let sc = scale(&tau0);
        for i in 0..n {
            prop_assert!((tau[i] - tau0[i]).abs() < EXACT_TOL * sc, "joint {i}: {} vs {}", tau[i], tau0[i]);
        }
    }

    #[test]
    fn slotine_li_coriolis_columns_make_mdot_minus_two_c_skew(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut sl = SlotineLiWs::new(&model);
        let g = gravity(&model, &mut ws, &s.q);
        let zero = vec![0.0; n];
        let mut c = mat(n, n);
        let mut tau = vec![0.0; n];
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            slotine_li_torque(&model, &mut sl, &s.q, &s.qd, &e, &zero, &mut tau).unwrap();
            for i in 0..n {
                c[(i, k)] = tau[i] - g[i];
            }
        }
        let mp = mass_matrix(&model, &mut ws, &axpy(&s.q, H, &s.qd));
        let mm = mass_matrix(&model, &mut ws, &axpy(&s.q, -H, &s.qd));
        let mdot = (&mp - &mm) / (2.0 * H);
        let k = &mdot - 2.0 * &c;
        let sk = (&k + k.transpose()).abs().max();
        let sc = mp.abs().max().max(mdot.abs().max()).max(1.0);
        prop_assert!(sk < FD_TOL * sc, "asymmetry {sk} (scale {sc})");
        // And the columns are the Coriolis matrix itself.
        let mut c0 = mat(n, n);
        coriolis_matrix(&model, &mut ws.coriolis, &s.q, &s.qd, &mut c0).unwrap();
        let dc = (&c - &c0).abs().max();
        prop_assert!(dc < EXACT_TOL * c0.abs().max().max(scale(g.as_slice())), "C differs by {dc}");
    }

    #[test]
    fn momentum_regressor_gives_momentum_and_energy_gradient(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut mws = MomentumRegressorWs::new(&model);
        let (mut yp, mut yr) = (mat(n, 10 * n), mat(n, 10 * n));
        momentum_regressor(&model, &mut mws, &s.q, &s.qd, &mut yp, &mut yr).unwrap();
        let pi = DVector::from_vec(model.parameters());
        let (p, r) = (plus_armature(&model, &s.qd, &yp * &pi), &yr * &pi);
        let qd = col(&s.qd);
        let m = mass_matrix(&model, &mut ws, &s.q);
        let p0 = &m * &qd;
        let psc = vscale(&p0);
        for i in 0..n {
            prop_assert!((p[i] - p0[i]).abs() < EXACT_TOL * psc, "momentum {i}: {} vs {}", p[i], p0[i]);
        }
        let k = kinetic_energy(&model, &mut ws.rnea, &s.q, &s.qd).unwrap();
        let qdp = qd.dot(&p);
        prop_assert!((qdp - 2.0 * k).abs() < EXACT_TOL * k.abs().max(1.0), "qd . p {qdp} vs 2K {}", 2.0 * k);
        let g = gravity(&model, &mut ws, &s.q);
        let mut dk = DVector::zeros(n);
        for j in 0..n {
            let (mut qp, mut qm) = (s.q.clone(), s.q.clone());
            qp[j] += H;
            qm[j] -= H;
            let kp = kinetic_energy(&model, &mut ws.rnea, &qp, &s.qd).unwrap();
            let km = kinetic_energy(&model, &mut ws.rnea, &qm, &s.qd).unwrap();
            dk[j] = (kp - km) / (2.0 * H);
        }
        let r0 = &g - &dk;
        let sc = k.abs().max(vscale(&dk)).max(vscale(&g));
        for i in 0..n {
            prop_assert!((r[i] - r0[i]).abs() < FD_TOL * sc, "rest {i}: {} vs {} (scale {sc})", r[i], r0[i]);
        }
    }

    /// Slotine-Li: the estimated bodies' columns times their parameters plus the other
    /// bodies' share (one body wrench each) is the full regressor times every parameter.
    #[test]
    fn slotine_li_regressor_of_bodies_splits_the_full_one(seed in 0u64..1_000_000, n in 1usize..9, mask_bits in 0u32..512) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let (qdr, qddr) = reference(seed, n);
        let mut sl = SlotineLiWs::new(&model);
        let mut y = mat(n, 10 * n);
        slotine_li_regressor(&model, &mut sl, &s.q, &s.qd, &qdr, &qddr, &mut y).unwrap();
        let pi = DVector::from_vec(model.parameters());
        let full = &y * &pi;
        let bodies: Vec<bool> = (0..n).map(|i| mask_bits & (1 << i) != 0).collect();
        let mut yb = DMatrix::from_element(n, 10 * n, f64::NAN);
        let mut known = vec![f64::NAN; n];
        slotine_li_regressor_of_bodies(&model, &mut sl, &s.q, &s.qd, &qdr, &qddr, &bodies, &mut yb, &mut known).unwrap();
        let sc = vscale(&full);
        for j in 0..n {
            let mut t = known[j];
            for i in (0..n).filter(|&i| bodies[i]) {
                for k in 0..10 {
                    prop_assert_eq!(yb[(j, 10 * i + k)], y[(j, 10 * i + k)]);
                    t += yb[(j, 10 * i + k)] * pi[10 * i + k];
                }
            }
            prop_assert!((t - full[j]).abs() <= EXACT_TOL * sc, "row {j}: {t} vs {}", full[j]);
        }
    }

    /// The estimated bodies' columns times their parameters plus the other bodies' share
    /// (one inertia product each) is the full regressor times every parameter.
    #[test]
    fn momentum_regressor_of_bodies_splits_the_full_one(seed in 0u64..1_000_000, n in 1usize..9, mask_bits in 0u32..512) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut mws = MomentumRegressorWs::new(&model);
        let (mut yp, mut yr) = (mat(n, 10 * n), mat(n, 10 * n));
        momentum_regressor(&model, &mut mws, &s.q, &s.qd, &mut yp, &mut yr).unwrap();
        let pi = DVector::from_vec(model.parameters());
        let (p_full, r_full) = (&yp * &pi, &yr * &pi);
        let bodies: Vec<bool> = (0..n).map(|i| mask_bits & (1 << i) != 0).collect();
        // Poison the matrices: the other bodies' columns must not be read.
        let (mut bp, mut br) = (DMatrix::from_element(n, 10 * n, f64::NAN), DMatrix::from_element(n, 10 * n, f64::NAN));
        let (mut pk, mut rk) = (vec![f64::NAN; n], vec![f64::NAN; n]);
        momentum_regressor_of_bodies(&model, &mut mws, &s.q, &s.qd, &bodies, &mut bp, &mut br, &mut pk, &mut rk).unwrap();
        let sc = vscale(&p_full).max(vscale(&r_full));
        for j in 0..n {
            let (mut p, mut r) = (pk[j], rk[j]);
            for i in (0..n).filter(|&i| bodies[i]) {
                for k in 0..10 {
                    prop_assert_eq!(bp[(j, 10 * i + k)], yp[(j, 10 * i + k)]);
                    p += bp[(j, 10 * i + k)] * pi[10 * i + k];
                    r += br[(j, 10 * i + k)] * pi[10 * i + k];
                }
            }
            prop_assert!((p - p_full[j]).abs() <= EXACT_TOL * sc, "momentum {j}: {p} vs {}", p_full[j]);
            prop_assert!((r - r_full[j]).abs() <= EXACT_TOL * sc, "rest {j}: {r} vs {}", r_full[j]);
        }
    }

    #[test]
    fn lagrange_with_momentum_regressor_is_rnea(seed in 0u64..1_000_000, n in 1usize..9) {
        let model = random_tree(seed, n);
        let s = random_state(seed, n);
        let mut ws = Workspace::new(&model);
        let mut mws = MomentumRegressorWs::new(&model);
        let pi = DVector::from_vec(model.parameters());
        let (mut yp, mut yr) = (mat(n, 10 * n), mat(n, 10 * n));
        // d/dt (M qd) along the motion (q + t qd, qd + t qdd), by central differences of the
        // momentum regressor itself.
        let (qp, qdp) = (axpy(&s.q, H, &s.qd), axpy(&s.qd, H, &s.qdd));
        momentum_regressor(&model, &mut mws, &qp, &qdp, &mut yp, &mut yr).unwrap();
        let pp = plus_armature(&model, &qdp, &yp * &pi);
        let (qm, qdm) = (axpy(&s.q, -H, &s.qd), axpy(&s.qd, -H, &s.qdd));
        momentum_regressor(&model, &mut mws, &qm, &qdm, &mut yp, &mut yr).unwrap();
        let pm = plus_armature(&model, &qdm, &yp * &pi);
        let pdot = (&pp - &pm) / (2.0 * H);
        // The same derivative through the mass matrix.
        let mp = mass_matrix(&model, &mut ws, &qp) * col(&qdp);
        let mm = mass_matrix(&model, &mut ws, &qm) * col(&qdm);
        let mdot_qd = (mp - mm) / (2.0 * H);
        momentum_regressor(&model, &mut mws, &s.q, &s.qd, &mut yp, &mut yr).unwrap();
        let r = &yr * &pi;
        let mut tau = vec![0.0; n];
        rnea(&model, &mut ws.rnea, &s.q, &s.qd, &s.qdd, &mut tau).unwrap();
        let sc = vscale(&pp).max(vscale(&pdot)).max(vscale(&r)).max(scale(&tau));
        for i in 0..n {
            let lhs = pdot[i] + r[i];
            prop_assert!((lhs - tau[i]).abs() < FD_TOL * sc, "joint {i}: {lhs} vs {} (scale {sc})", tau[i]);
            prop_assert!((mdot_qd[i] + r[i] - tau[i]).abs() < FD_TOL * sc, "joint {i} via M");
        }
    }
}

#[test]
fn wrong_sizes_are_reported() {
    let model = random_tree(1, 3);
    let mut sl = SlotineLiWs::new(&model);
    let z = [0.0; 3];
    let mut y = mat(3, 29);
    let err = slotine_li_regressor(&model, &mut sl, &z, &z, &z, &z, &mut y).unwrap_err();
    assert!(err.to_string().contains("3x29, expected 3x30"), "{err}");
    let err = slotine_li_torque(&model, &mut sl, &z, &z, &[0.0; 2], &z, &mut [0.0; 3]).unwrap_err();
    assert!(
        err.to_string().contains("qd_r has size 2, expected 3"),
        "{err}"
    );
    let mut mws = MomentumRegressorWs::new(&model);
    let (mut yp, mut yr) = (mat(3, 30), mat(2, 30));
    let err = momentum_regressor(&model, &mut mws, &z, &z, &mut yp, &mut yr).unwrap_err();
    assert!(err.to_string().contains("2x30"), "{err}");
    let other = random_tree(2, 4);
    let z4 = [0.0; 4];
    assert!(matches!(
        slotine_li_torque(&other, &mut sl, &z4, &z4, &z4, &z4, &mut [0.0; 4]),
        Err(DynError::Workspace { .. })
    ));
    assert!(matches!(
        momentum_regressor(&other, &mut mws, &z4, &z4, &mut mat(4, 40), &mut mat(4, 40)),
        Err(DynError::Workspace { .. })
    ));
}
