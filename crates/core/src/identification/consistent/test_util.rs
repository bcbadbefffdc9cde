//! Shared helpers of the tests of [`super`]: random consistent bodies, the ridge solution,
//! the independent KKT certificate, the infeasible test problem.

use nalgebra::{Cholesky, DMatrix, DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::*;
use crate::model::Inertia;

pub(super) const TOL: f64 = 1e-10;

pub(super) fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

pub(super) fn random_matrix(rng: &mut ChaCha8Rng, m: usize, p: usize) -> DMatrix<f64> {
    DMatrix::from_fn(m, p, |_, _| normal(rng))
}

/// Parameters of the body with mass `m`, centre of mass `c` and principal second moments
/// about the centre of mass `s` (>= 0) in a random orientation.
pub(super) fn body(rng: &mut ChaCha8Rng, m: f64, c: Vector3<f64>, s: [f64; 3]) -> [f64; 10] {
    let q = Quaternion::new(normal(rng), normal(rng), normal(rng), normal(rng));
    let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix();
    // Principal moments from the second moments: I_1 = s_2 + s_3 etc. (triangle inequality).
    let i_principal = Matrix3::from_diagonal(&Vector3::new(s[1] + s[2], s[0] + s[2], s[0] + s[1]));
    let i_c = r.matrix() * i_principal * r.matrix().transpose();
    Inertia::from_mass_com_inertia(m, c, i_c).parameters()
}

/// A random consistent body of mass about `mass` and size about `size`.
pub(super) fn random_body(rng: &mut ChaCha8Rng, mass: f64, size: f64) -> [f64; 10] {
    let m = mass * rng.random_range(0.5..2.0);
    let c = Vector3::new(normal(rng), normal(rng), normal(rng)) * (0.5 * size);
    let s = std::array::from_fn(|_| m * size * size * rng.random_range(0.05..1.0));
    body(rng, m, c, s)
}

pub(super) fn indices(first: usize) -> [usize; 10] {
    std::array::from_fn(|k| first + k)
}

pub(super) fn rho_d(pb: &ConsistentProblem<'_>) -> DVector<f64> {
    match pb.prior_scale {
        Some(d) => d * pb.prior_weight,
        None => DVector::from_element(pb.a.ncols(), pb.prior_weight),
    }
}

pub(super) fn hessian(pb: &ConsistentProblem<'_>) -> DMatrix<f64> {
    pb.a.transpose() * pb.a + DMatrix::from_diagonal(&rho_d(pb))
}

pub(super) fn objective(pb: &ConsistentProblem<'_>, x: &DVector<f64>) -> f64 {
    let dx = x - pb.prior;
    0.5 * (pb.a * x - pb.b).norm_squared() + 0.5 * dx.dot(&rho_d(pb).component_mul(&dx))
}

/// The ridge solution `(A^T A + rho D)^-1 (A^T b + rho D x_0)`, by LU.
pub(super) fn ridge(pb: &ConsistentProblem<'_>) -> DVector<f64> {
    let rhs = pb.a.transpose() * pb.b + rho_d(pb).component_mul(pb.prior);
    hessian(pb).lu().solve(&rhs).unwrap()
}

/// `|x_k - y_k| <= sqrt(2 gap (H^-1)_kk)` for all k: what `f(x) - f(y) <= gap` implies when
/// `y` minimises `f` over a convex set containing `x` (`f(x) - f(y) >= 1/2 ||x - y||_H^2`).
pub(super) fn assert_within_gap(
    pb: &ConsistentProblem<'_>,
    x: &DVector<f64>,
    y: &DVector<f64>,
    gap: f64,
    skip: &[usize],
) {
    let h_inv = hessian(pb).try_inverse().unwrap();
    for k in (0..x.len()).filter(|k| !skip.contains(k)) {
        let bound = (2.2 * gap * h_inv[(k, k)]).sqrt() + 1e-12 * y[k].abs();
        assert!(
            (x[k] - y[k]).abs() <= bound,
            "x[{k}] = {} vs {}: bound {bound}",
            x[k],
            y[k]
        );
    }
}

/// A rigorous bound of `f(x) - p*` by weak duality, from the barrier's multipliers with the
/// Newton correction (`Z = J^-1 / t` alone leaves a stationarity residual that the inverse
/// Hessian amplifies near an active constraint): with the Newton step `dx` of `t f + phi` at
/// `x`, `Z_i = (W - W J(dx) W) / t` (`W = J^-1`; PSD iff the eigenvalues of `M = L^-1 J(dx)
/// L^-T` are `<= 1`) and `lambda_j = (1 - dx_j / x_j) / (t x_j)` make `x^ = x + dx` stationary
/// for the Lagrangian; the dual value is `L(x^, Z) - 1/2 r'^T H^-1 r'` with `r'` the residual
/// left (rounding), so `f(x) - p* <= f(x) - f(x^) + sum tr(Z_i J_i(x^)) + sum lambda_j x^_j + 1/2
/// r'^T H^-1 r'`. Written independently of the solver. Returns the bound and `tr(Z J)`'s sum.
pub(super) fn certificate(pb: &ConsistentProblem<'_>, fit: &ConsistentFit) -> (f64, f64) {
    let p = pb.a.ncols();
    let nu = (4 * pb.bodies.len() + pb.nonnegative.len()) as f64;
    let t = nu / fit.gap_bound;
    let x = &fit.x;
    let h = hessian(pb);
    let grad = pb.a.transpose() * (pb.a * x - pb.b) + rho_d(pb).component_mul(&(x - pb.prior));
    let e = unit_pseudo_inertias();
    // The barrier's gradient and Hessian at x.
    let mut rt = &grad * t;
    let mut ht = &h * t;
    let mut w_of = Vec::new();
    for idx in &pb.bodies {
        let chol = Cholesky::new(pseudo_inertia(&gather(x, idx))).unwrap();
        let w = chol.inverse();
        for k in 0..10 {
            rt[idx[k]] -= (w * e[k]).trace();
            for l in 0..10 {
                ht[(idx[k], idx[l])] += (w * e[k] * w * e[l]).trace();
            }
        }
        w_of.push((chol.l(), w));
    }
    for &j in &pb.nonnegative {
        rt[j] -= 1.0 / x[j];
        ht[(j, j)] += 1.0 / (x[j] * x[j]);
    }
    // Newton step, Jacobi-scaled.
    let sc = DVector::from_fn(p, |k, _| 1.0 / ht[(k, k)].sqrt());
    let hs = DMatrix::from_fn(p, p, |r, c| ht[(r, c)] * sc[r] * sc[c]);
    let dx = hs
        .cholesky()
        .unwrap()
        .solve(&(-rt.component_mul(&sc)))
        .component_mul(&sc);
    // The dual point and what it leaves.
    let mut c = DVector::zeros(p);
    let mut complementarity = 0.0;
    let mut slack = 0.0;
    for (idx, (l, w)) in pb.bodies.iter().zip(&w_of) {
        let dj = pseudo_inertia(&gather(&dx, idx));
        let y = l.solve_lower_triangular(&dj).unwrap();
        let m = l.solve_lower_triangular(&y.transpose()).unwrap();
        let m = 0.5 * (m + m.transpose());
        assert!(
            m.symmetric_eigen().eigenvalues.max() <= 1.0,
            "Z is positive semi-definite"
        );
        let z = (w - w * dj * w) / t;
        for k in 0..10 {
            c[idx[k]] += (z * e[k]).trace();
        }
        complementarity += (4.0 - (m * m).trace()) / t; // tr(Z J(x^))
        slack += (w * pseudo_inertia(&gather(x, idx))).trace() / t; // tr(J^-1 J) / t = 4 / t
    }
    for &j in &pb.nonnegative {
        let ratio = dx[j] / x[j];
        assert!(ratio <= 1.0, "lambda >= 0");
        c[j] += (1.0 - ratio) / (t * x[j]);
        complementarity += (1.0 - ratio * ratio) / t; // lambda x^
        slack += 1.0 / t;
    }
    let residual = &grad + &h * &dx - &c;
    let f_drop = -grad.dot(&dx) - 0.5 * dx.dot(&(&h * &dx)); // f(x) - f(x^), exact
    let bound =
        f_drop + complementarity + 0.5 * residual.dot(&h.cholesky().unwrap().solve(&residual));
    (bound, slack)
}

/// Two bodies whose least-squares values are inconsistent at very different scales (a
/// negative 5 g mass of centimetre size; a 40 kg, 0.5 m body violating the triangle
/// inequality) and a friction coefficient with a negative least-squares value.
pub(super) fn infeasible_problem() -> (DMatrix<f64>, DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut x_ls = DVector::zeros(22);
    let mut small = random_body(&mut rng, 5e-3, 0.01);
    small[0] = -small[0];
    x_ls.rows_mut(0, 10).copy_from_slice(&small);
    // I_xx = 3 > I_yy + I_zz = 2.5 about the centre of mass.
    let big = Inertia::from_mass_com_inertia(
        40.0,
        Vector3::new(0.1, -0.2, 0.05),
        Matrix3::from_diagonal(&Vector3::new(3.0, 1.0, 1.5)),
    );
    x_ls.rows_mut(10, 10).copy_from_slice(&big.parameters());
    x_ls[20] = -0.3; // friction
    x_ls[21] = 0.7; // an unconstrained offset
    let a = random_matrix(&mut rng, 400, 22);
    let b = &a * &x_ls;
    let mut prior = DVector::zeros(22);
    prior
        .rows_mut(0, 10)
        .copy_from_slice(&random_body(&mut rng, 5e-3, 0.01));
    prior
        .rows_mut(10, 10)
        .copy_from_slice(&random_body(&mut rng, 40.0, 0.5));
    (a, b, prior, x_ls)
}
