//! Tests of [`super`] with active constraints: the KKT certificate, independence of the
//! start, an arm-sized problem.

use nalgebra::{Cholesky, DVector, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::test_util::*;
use super::*;
use crate::estimation::consistency::ConsistencyProjection;

#[test]
fn infeasible_optimum_is_feasible_with_a_kkt_certificate() {
    let (a, b, prior, x_ls) = infeasible_problem();
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![indices(0), indices(10)],
        nonnegative: vec![20],
        prior: &prior,
        prior_weight: 0.0,
        prior_scale: None,
    };
    let fit = pb.solve(TOL).unwrap();
    // Feasible: every J positive definite.
    for (i, idx) in pb.bodies.iter().enumerate() {
        let j = pseudo_inertia(&gather(&fit.x, idx));
        assert!(fit.min_eigenvalue[i] > 0.0 && Cholesky::new(j).is_some());
    }
    assert!(fit.x[20] > 0.0);
    // Some constraint is active: the least-squares optimum (unique, A has full column rank) is
    // infeasible.
    let relative_min = (0..2)
        .map(|i| fit.min_eigenvalue[i] / pseudo_inertia(&gather(&fit.x, &pb.bodies[i])).norm())
        .fold(f64::INFINITY, f64::min)
        .min(fit.x[20] / 0.3);
    assert!(relative_min <= 1e-4, "{relative_min}");
    // Worse than the infeasible unconstrained optimum (f = 0), better than the feasible point
    // made by projecting it (eigenvalue clipping at the bodies' sizes, friction to 0).
    let mut projected = x_ls.clone();
    for (idx, len) in pb.bodies.iter().zip([0.01, 0.5]) {
        let mut q = gather(&projected, idx);
        ConsistencyProjection::scaled(len).unwrap().project(&mut q);
        for k in 0..10 {
            projected[idx[k]] = q[k];
        }
    }
    projected[20] = 0.0;
    assert!(fit.objective > objective(&pb, &x_ls));
    assert!(
        fit.objective <= objective(&pb, &projected),
        "{} vs {}",
        fit.objective,
        objective(&pb, &projected)
    );
    // KKT: the barrier's multipliers certify optimality within ~gap_bound.
    let (bound, slack) = certificate(&pb, &fit);
    println!(
        "infeasible: {} Newton steps, gap_bound {:.3e}, certified {bound:.3e}, min \
         eigenvalues {:?}, friction {:.3e}",
        fit.newton_steps, fit.gap_bound, fit.min_eigenvalue, fit.x[20]
    );
    assert!(
        (slack - fit.gap_bound).abs() <= 1e-2 * fit.gap_bound,
        "tr(Z J) = nu / t (up to the rounding of J^-1 J with J near singular)"
    );
    assert!(
        bound <= 2.0 * fit.gap_bound,
        "certified gap {bound} vs {}",
        fit.gap_bound
    );
    assert!(fit.gap_bound <= 1.01 * TOL * fit.objective);
}

#[test]
fn the_start_does_not_change_the_optimum() {
    // rho = 0: the prior only chooses the start (the unconstrained optimum is infeasible). A
    // consistent prior, a zero one (every block repaired from x_u's scales) and the
    // inconsistent least-squares values themselves (repaired from their own scales).
    let (a, b, consistent, x_ls) = infeasible_problem();
    let zero = DVector::zeros(22);
    let solve = |prior: &DVector<f64>| {
        let pb = ConsistentProblem {
            a: &a,
            b: &b,
            bodies: vec![indices(0), indices(10)],
            nonnegative: vec![20],
            prior,
            prior_weight: 0.0,
            prior_scale: None,
        };
        pb.solve(TOL).unwrap()
    };
    let reference = solve(&consistent);
    let h_inv = (a.transpose() * &a).try_inverse().unwrap();
    for prior in [&zero, &x_ls] {
        let fit = solve(prior);
        let gap = fit.gap_bound.max(reference.gap_bound);
        assert!((fit.objective - reference.objective).abs() <= 1.1 * gap);
        // Both within their gap of the unique optimum: ||x - x*||_H^2 <= 2 gap each.
        for k in 0..22 {
            let bound = 2.0 * (2.2 * gap * h_inv[(k, k)]).sqrt();
            assert!((fit.x[k] - reference.x[k]).abs() <= bound, "x[{k}]");
        }
    }
}

/// A 7-body arm's size (70 inertial + 14 friction + 7 offset = 91 parameters), rank
/// deficient like a full regressor (rank 64), a tiny prior weight, noisy data; the bodies are
/// thin (one second moment 1e-3 of the others) and half the friction coefficients zero, so the
/// least-squares optimum is inconsistent. Prints timings (`--nocapture`).
#[test]
fn arm_sized_problem_p91() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (m, p) = (50_000, 91);
    let mut truth = DVector::zeros(p);
    for i in 0..7 {
        let mass = 4.0 / (1.0 + i as f64);
        let size = 0.3 / (1.0 + 0.3 * i as f64);
        let c = Vector3::new(normal(&mut rng), normal(&mut rng), normal(&mut rng)) * (0.5 * size);
        let ml2 = mass * size * size;
        let body = body(&mut rng, mass, c, [1e-3 * ml2, 0.3 * ml2, 0.5 * ml2]);
        truth.rows_mut(10 * i, 10).copy_from_slice(&body);
    }
    // Viscous friction (70..77) zero, Coulomb (77..84) positive.
    for j in 77..84 {
        truth[j] = rng.random_range(0.0..0.5);
    }
    for j in 84..91 {
        truth[j] = rng.random_range(-0.2..0.2);
    }
    let r = random_matrix(&mut rng, m, 64);
    let mix = random_matrix(&mut rng, 64, p);
    let a = r * mix;
    let b = &a * &truth + DVector::from_fn(m, |_, _| 3.0 * normal(&mut rng));
    let prior = truth.map(|v| v * 0.8);
    let mean_diag = (0..p).map(|k| a.column(k).norm_squared()).sum::<f64>() / p as f64;
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: (0..7).map(|i| indices(10 * i)).collect(),
        nonnegative: (70..84).collect(),
        prior: &prior,
        prior_weight: 1e-9 * mean_diag,
        prior_scale: None,
    };
    let x_r = ridge(&pb);
    let inconsistent = pb
        .bodies
        .iter()
        .filter(|idx| Cholesky::new(pseudo_inertia(&gather(&x_r, idx))).is_none())
        .count();
    let negative = pb.nonnegative.iter().filter(|&&j| x_r[j] < 0.0).count();
    assert!(
        inconsistent + negative > 0,
        "the test needs an infeasible ridge solution"
    );
    let start = std::time::Instant::now();
    let normal_eq = Normal::new(&pb);
    let t_normal = start.elapsed();
    let gram_ref = a.tr_mul(&a);
    assert!((&normal_eq.gram - &gram_ref).amax() <= 1e-12 * gram_ref.amax());
    let start = std::time::Instant::now();
    let fit = pb.solve(1e-8).unwrap();
    let t_solve = start.elapsed();
    let (bound, _) = certificate(&pb, &fit);
    println!(
        "p = {p}, m = {m}: normal equations {t_normal:?}, whole solve {t_solve:?}, {} Newton \
         steps; ridge solution: {inconsistent} inconsistent bodies, {negative} negative \
         frictions; objective {:.6e}, gap_bound {:.3e}, certified gap {bound:.3e}, min \
         eigenvalues {:?}",
        fit.newton_steps, fit.objective, fit.gap_bound, fit.min_eigenvalue
    );
    assert!(fit.min_eigenvalue.iter().all(|v| *v > 0.0));
    assert!(fit.gap_bound <= 1.01e-8 * fit.objective);
    assert!(
        bound <= 2.0 * fit.gap_bound,
        "certified {bound} vs {}",
        fit.gap_bound
    );
}
