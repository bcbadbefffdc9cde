//! Tests of [`super`]: unconstrained and exact optima, active nonnegativity, input
//! validation, determinism.

use nalgebra::{Cholesky, DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::test_util::*;
use super::*;

#[test]
fn feasible_unconstrained_optimum_is_the_ridge_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut truth = DVector::zeros(22);
    truth
        .rows_mut(0, 10)
        .copy_from_slice(&random_body(&mut rng, 2.0, 0.2));
    truth
        .rows_mut(10, 10)
        .copy_from_slice(&random_body(&mut rng, 0.5, 0.05));
    truth[20] = 0.8;
    truth[21] = 0.3;
    let a = random_matrix(&mut rng, 300, 22);
    let b = &a * &truth + DVector::from_fn(300, |_, _| 1e-4 * normal(&mut rng));
    let prior = truth.map(|v| v * 1.3);
    let d = DVector::from_fn(22, |_, _| rng.random_range(0.5..2.0));
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![indices(0), indices(10)],
        nonnegative: vec![20, 21],
        prior: &prior,
        prior_weight: 1e-2,
        prior_scale: Some(&d),
    };
    let x_r = ridge(&pb);
    // Precondition: the ridge solution is strictly feasible.
    for idx in &pb.bodies {
        assert!(Cholesky::new(pseudo_inertia(&gather(&x_r, idx))).is_some());
    }
    let fit = pb.solve(TOL).unwrap();
    let f_r = objective(&pb, &x_r);
    assert!(
        fit.gap_bound > 0.0
            && fit.gap_bound
                <= 1.01 * TOL * fit.objective.max(TOL * objective(&pb, &DVector::zeros(22)))
    );
    assert!(fit.objective >= f_r * (1.0 - 1e-12));
    assert!(
        fit.objective <= f_r + 1.1 * fit.gap_bound,
        "{} vs {f_r}",
        fit.objective
    );
    assert_within_gap(&pb, &fit.x, &x_r, fit.gap_bound, &[]);
    assert!(fit.min_eigenvalue.iter().all(|v| *v > 0.0));
}

#[test]
fn recovers_a_consistent_truth_from_exact_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut truth = DVector::zeros(20);
    truth
        .rows_mut(0, 10)
        .copy_from_slice(&random_body(&mut rng, 3.0, 0.3));
    truth
        .rows_mut(10, 10)
        .copy_from_slice(&random_body(&mut rng, 1.0, 0.1));
    let a = random_matrix(&mut rng, 200, 20);
    let b = &a * &truth;
    let prior = DVector::zeros(20);
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![indices(0), indices(10)],
        nonnegative: vec![],
        prior: &prior,
        prior_weight: 0.0,
        prior_scale: None,
    };
    let fit = pb.solve(TOL).unwrap();
    let err = (&fit.x - &truth).norm() / truth.norm();
    assert!(err <= 1e-6, "relative error {err}");
    assert!(fit.objective <= 1e-12 * b.norm_squared());
}

#[test]
fn negative_least_squares_friction_ends_at_zero() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let a = random_matrix(&mut rng, 100, 4);
    let x_ls = DVector::from_vec(vec![1.0, -2.0, -0.3, 0.5]);
    let b = &a * &x_ls + DVector::from_fn(100, |_, _| 0.01 * normal(&mut rng));
    let prior = DVector::zeros(4);
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![],
        nonnegative: vec![2],
        prior: &prior,
        prior_weight: 0.0,
        prior_scale: None,
    };
    assert!(ridge(&pb)[2] < -0.2);
    let fit = pb.solve(TOL).unwrap();
    // Exact optimum: x_2 = 0, the others least squares without column 2.
    let a3 = a.clone().remove_column(2);
    let y3 = (a3.transpose() * &a3)
        .cholesky()
        .unwrap()
        .solve(&(a3.transpose() * &b));
    let exact = DVector::from_vec(vec![y3[0], y3[1], 0.0, y3[2]]);
    assert!(fit.x[2] > 0.0);
    assert_within_gap(&pb, &fit.x, &exact, fit.gap_bound, &[]);
    assert!(fit.x[2] <= 1e-4, "{}", fit.x[2]);
    assert!(fit.objective <= objective(&pb, &exact) + 1.1 * fit.gap_bound);
}

#[test]
fn plain_ridge_without_constraints() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let a = random_matrix(&mut rng, 30, 5);
    let b = DVector::from_fn(30, |_, _| normal(&mut rng));
    let prior = DVector::from_element(5, 1.0);
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![],
        nonnegative: vec![],
        prior: &prior,
        prior_weight: 0.5,
        prior_scale: None,
    };
    let fit = pb.solve(TOL).unwrap();
    assert_eq!(fit.gap_bound, 0.0);
    assert!((&fit.x - ridge(&pb)).amax() <= 1e-12 * ridge(&pb).amax());
    // No data at all: the prior alone.
    let (a0, b0) = (DMatrix::zeros(0, 5), DVector::zeros(0));
    let fit = ConsistentProblem {
        a: &a0,
        b: &b0,
        ..pb
    }
    .solve(TOL)
    .unwrap();
    assert!((&fit.x - &prior).amax() <= 1e-15);
    // The objective of that rounding: 1/2 rho 5 (1e-15)^2.
    assert!(
        fit.objective <= 0.5 * 0.5 * 5.0 * 1e-30,
        "{}",
        fit.objective
    );
}

#[test]
fn bad_input_names_the_field() {
    let a = DMatrix::from_element(12, 11, 1.0);
    let b = DVector::from_element(12, 1.0);
    let prior = DVector::from_element(11, 1.0);
    let good = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![indices(0)],
        nonnegative: vec![10],
        prior: &prior,
        prior_weight: 1.0,
        prior_scale: None,
    };
    let field_of = |r: Result<ConsistentFit, IdentError>| match r {
        Err(IdentError::Config { field, .. }) => field,
        Err(IdentError::Length { what, .. }) => what,
        other => panic!("expected an input error, got {other:?}"),
    };
    let short_b = DVector::from_element(11, 1.0);
    assert_eq!(
        field_of(
            ConsistentProblem {
                b: &short_b,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "b"
    );
    let short_prior = DVector::from_element(10, 1.0);
    assert_eq!(
        field_of(
            ConsistentProblem {
                prior: &short_prior,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "prior"
    );
    assert_eq!(
        field_of(
            ConsistentProblem {
                prior_scale: Some(&b),
                ..good.clone()
            }
            .solve(TOL)
        ),
        "prior_scale"
    );
    let mut body = indices(0);
    body[3] = 11;
    assert_eq!(
        field_of(
            ConsistentProblem {
                bodies: vec![body],
                ..good.clone()
            }
            .solve(TOL)
        ),
        "bodies[0][3]"
    );
    body[3] = 0;
    assert_eq!(
        field_of(
            ConsistentProblem {
                bodies: vec![body],
                ..good.clone()
            }
            .solve(TOL)
        ),
        "bodies[0][3]"
    );
    assert_eq!(
        field_of(
            ConsistentProblem {
                nonnegative: vec![11],
                ..good.clone()
            }
            .solve(TOL)
        ),
        "nonnegative[0]"
    );
    assert_eq!(
        field_of(
            ConsistentProblem {
                nonnegative: vec![4],
                ..good.clone()
            }
            .solve(TOL)
        ),
        "nonnegative[0]"
    );
    let mut a_nan = a.clone();
    a_nan[(5, 7)] = f64::NAN;
    assert_eq!(
        field_of(
            ConsistentProblem {
                a: &a_nan,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "a[(5, 7)]"
    );
    let mut b_nan = b.clone();
    b_nan[3] = f64::INFINITY;
    assert_eq!(
        field_of(
            ConsistentProblem {
                b: &b_nan,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "b[3]"
    );
    assert_eq!(
        field_of(
            ConsistentProblem {
                prior_weight: -1.0,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "prior_weight"
    );
    assert_eq!(
        field_of(
            ConsistentProblem {
                prior_weight: f64::NAN,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "prior_weight"
    );
    assert_eq!(field_of(good.solve(0.0)), "tolerance");
    assert_eq!(field_of(good.solve(f64::NAN)), "tolerance");
    let zero_b = DVector::zeros(12);
    assert_eq!(
        field_of(
            ConsistentProblem {
                b: &zero_b,
                prior_weight: 0.0,
                ..good.clone()
            }
            .solve(TOL)
        ),
        "b"
    );
    // A parameter nothing determines: a numerical error naming the Newton system, no panic.
    let a_zero = DMatrix::zeros(12, 11);
    match (ConsistentProblem {
        a: &a_zero,
        bodies: vec![],
        nonnegative: vec![],
        prior_weight: 0.0,
        prior: &prior,
        ..good.clone()
    })
    .solve(TOL)
    {
        Err(IdentError::Numerical { what, .. }) => assert_eq!(what, "barrier Newton system"),
        other => panic!("{other:?}"),
    }
    // The good problem itself solves.
    assert!(good.solve(TOL).is_ok());
}

#[test]
fn two_solves_are_bit_identical() {
    let (a, b, prior, _) = infeasible_problem();
    let pb = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: vec![indices(0), indices(10)],
        nonnegative: vec![20],
        prior: &prior,
        prior_weight: 1e-9,
        prior_scale: None,
    };
    let (f1, f2) = (pb.solve(TOL).unwrap(), pb.solve(TOL).unwrap());
    assert!(f1
        .x
        .iter()
        .zip(f2.x.iter())
        .all(|(u, v)| u.to_bits() == v.to_bits()));
    assert_eq!(f1, f2);
}
