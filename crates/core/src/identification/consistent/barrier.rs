//! The constraints of [`super`]: the pseudo-inertias' log-barrier (gradient, Hessian, the
//! exact line-search ratios), strict feasibility, and the strictly feasible start. "Module
//! doc" below is [`super`]'s.

use nalgebra::{Cholesky, DMatrix, DVector, Matrix4, SymmetricEigen};

use super::{gather, numerical, ConsistentProblem, IdentError};
use crate::estimation::consistency::pseudo_inertia;
use crate::model::PARAMS_PER_BODY;

/// Relative eigenvalue margin for a start to count as strictly inside.
const ACCEPT_MARGIN: f64 = 1e-6;
/// Relative eigenvalue margin a repaired start gets.
const START_MARGIN: f64 = 0.1;
/// Scales of a body whose prior and unconstrained fit give none: kg, m.
const DEFAULT_MASS: f64 = 1.0;
const DEFAULT_LENGTH: f64 = 0.1;
/// Iterations of the 4 x 4 symmetric eigensolver.
const EIGEN_ITERATIONS: usize = 200;

/// `E_k = dJ / dx_k`: the pseudo-inertia of the `k`-th unit vector (`J` is linear).
pub(super) fn unit_pseudo_inertias() -> [Matrix4<f64>; PARAMS_PER_BODY] {
    std::array::from_fn(|k| {
        let mut e = [0.0; PARAMS_PER_BODY];
        e[k] = 1.0;
        pseudo_inertia(&e)
    })
}

/// The smallest and largest eigenvalue of a symmetric 4 x 4 matrix (Frobenius bounds if the
/// eigensolver fails).
pub(super) fn eigen_range(j: &Matrix4<f64>) -> (f64, f64) {
    match SymmetricEigen::try_new(*j, f64::EPSILON, EIGEN_ITERATIONS) {
        Some(e) => (e.eigenvalues.min(), e.eigenvalues.max()),
        None => {
            let n = j.norm();
            (-n, n)
        }
    }
}

/// A body's mass (kg) and length (m) scales, from its own parameters (module doc).
fn body_scale(p: &[f64; PARAMS_PER_BODY]) -> Option<(f64, f64)> {
    let m = p[0].abs();
    let tr_sigma = (0.5 * (p[4] + p[6] + p[9])).abs();
    let h = (p[1] * p[1] + p[2] * p[2] + p[3] * p[3]).sqrt();
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let l = if tr_sigma > 0.0 {
        (tr_sigma / m).sqrt()
    } else {
        h / m
    };
    (l > 0.0 && l.is_finite()).then_some((m, l))
}

/// `S J S` with `S = diag(1/L, 1/L, 1/L, 1)`.
fn scaled(j: &Matrix4<f64>, l: f64) -> Matrix4<f64> {
    let s = [1.0 / l, 1.0 / l, 1.0 / l, 1.0];
    Matrix4::from_fn(|r, c| j[(r, c)] * s[r] * s[c])
}

/// Strictly inside with the relative margin [`ACCEPT_MARGIN`], on the body's own scale.
fn body_inside(p: &[f64; PARAMS_PER_BODY]) -> bool {
    let j = pseudo_inertia(p);
    if p[0] <= 0.0 || Cholesky::new(j).is_none() {
        return false;
    }
    let Some((_, l)) = body_scale(p) else {
        return false;
    };
    let (lo, hi) = eigen_range(&scaled(&j, l));
    hi > 0.0 && lo > ACCEPT_MARGIN * hi
}

/// Adds the compact body `tau diag(L^2, L^2, L^2, 1)` (module doc) until strictly inside.
fn repair_body(
    p: &[f64; PARAMS_PER_BODY],
    fallback: Option<&[f64; PARAMS_PER_BODY]>,
    body: usize,
) -> Result<[f64; PARAMS_PER_BODY], IdentError> {
    let (mass, l) = body_scale(p)
        .or_else(|| fallback.and_then(body_scale))
        .unwrap_or((DEFAULT_MASS, DEFAULT_LENGTH));
    let (lo, hi) = eigen_range(&scaled(&pseudo_inertia(p), l));
    let mut tau = (START_MARGIN * hi.max(mass) - lo).max(START_MARGIN * mass);
    for _ in 0..64 {
        let mut q = *p;
        q[0] += tau;
        for k in [4, 6, 9] {
            q[k] += 2.0 * tau * l * l;
        }
        if Cholesky::new(pseudo_inertia(&q)).is_some() && q[0] > 0.0 {
            return Ok(q);
        }
        tau *= 2.0;
    }
    Err(numerical(
        format!("start of body {body}"),
        "no strictly feasible pseudo-inertia found by adding a compact body to the prior",
    ))
}

/// The constraints: bodies and nonnegatives.
pub(super) struct Barrier<'p> {
    pub(super) bodies: &'p [[usize; PARAMS_PER_BODY]],
    pub(super) nonnegative: &'p [usize],
    pub(super) e: [Matrix4<f64>; PARAMS_PER_BODY],
}

impl Barrier<'_> {
    pub(super) fn nu(&self) -> f64 {
        (4 * self.bodies.len() + self.nonnegative.len()) as f64
    }

    pub(super) fn strictly_feasible(&self, x: &DVector<f64>) -> bool {
        self.bodies
            .iter()
            .all(|idx| Cholesky::new(pseudo_inertia(&gather(x, idx))).is_some())
            && self.nonnegative.iter().all(|&j| x[j] > 0.0)
    }

    fn lost(body: usize) -> IdentError {
        numerical(
            format!("pseudo-inertia of body {body}"),
            "an iterate lost positive definiteness (Cholesky failed)",
        )
    }

    /// Adds `phi`'s gradient and Hessian.
    pub(super) fn add(
        &self,
        x: &DVector<f64>,
        grad: &mut DVector<f64>,
        hess: &mut DMatrix<f64>,
    ) -> Result<(), IdentError> {
        for (i, idx) in self.bodies.iter().enumerate() {
            let chol =
                Cholesky::new(pseudo_inertia(&gather(x, idx))).ok_or_else(|| Self::lost(i))?;
            let w = chol.inverse();
            let we: [Matrix4<f64>; PARAMS_PER_BODY] = std::array::from_fn(|k| w * self.e[k]);
            for k in 0..PARAMS_PER_BODY {
                grad[idx[k]] -= we[k].trace();
                for l in 0..=k {
                    // tr(W E_k W E_l)
                    let v = we[k].component_mul(&we[l].transpose()).sum();
                    hess[(idx[k], idx[l])] += v;
                    if l != k {
                        hess[(idx[l], idx[k])] += v;
                    }
                }
            }
        }
        for &j in self.nonnegative {
            let inv = 1.0 / x[j];
            grad[j] -= inv;
            hess[(j, j)] += inv * inv;
        }
        Ok(())
    }

    /// The ratios `r` with `phi(x + s d) - phi(x) = -sum ln(1 + s r)` (module doc).
    pub(super) fn ratios(
        &self,
        x: &DVector<f64>,
        d: &DVector<f64>,
    ) -> Result<Vec<f64>, IdentError> {
        let mut out = Vec::with_capacity(self.nu() as usize);
        for (i, idx) in self.bodies.iter().enumerate() {
            let chol =
                Cholesky::new(pseudo_inertia(&gather(x, idx))).ok_or_else(|| Self::lost(i))?;
            let l = chol.l();
            let dj = pseudo_inertia(&gather(d, idx));
            let fail = || {
                numerical(
                    format!("line search of body {i}"),
                    "triangular solve failed",
                )
            };
            let y = l.solve_lower_triangular(&dj).ok_or_else(fail)?;
            let z = l.solve_lower_triangular(&y.transpose()).ok_or_else(fail)?;
            let msym = 0.5 * (z + z.transpose());
            let e =
                SymmetricEigen::try_new(msym, f64::EPSILON, EIGEN_ITERATIONS).ok_or_else(|| {
                    numerical(
                        format!("line search of body {i}"),
                        "the eigensolver of L^-1 J(d) L^-T did not converge",
                    )
                })?;
            out.extend(e.eigenvalues.iter().copied());
        }
        for &j in self.nonnegative {
            out.push(d[j] / x[j]);
        }
        Ok(out)
    }
}

impl ConsistentProblem<'_> {
    /// Strictly feasible start (module doc); `true` if it is the unconstrained minimiser.
    pub(super) fn start(
        &self,
        x_u: Option<&DVector<f64>>,
        barrier: &Barrier<'_>,
    ) -> Result<(DVector<f64>, bool), IdentError> {
        let scale = |j: usize| {
            let s = self.prior[j].abs().max(x_u.map_or(0.0, |x| x[j].abs()));
            if s > 0.0 {
                s
            } else {
                1.0
            }
        };
        let inside = |x: &DVector<f64>| {
            self.bodies.iter().all(|idx| body_inside(&gather(x, idx)))
                && self
                    .nonnegative
                    .iter()
                    .all(|&j| x[j] > ACCEPT_MARGIN * scale(j))
                && barrier.strictly_feasible(x)
        };
        if let Some(x) = x_u {
            if inside(x) {
                return Ok((x.clone(), true));
            }
        }
        let mut x = self.prior.clone();
        for (i, idx) in self.bodies.iter().enumerate() {
            let p = gather(&x, idx);
            if !body_inside(&p) {
                let fallback = x_u.map(|xu| gather(xu, idx));
                let q = repair_body(&p, fallback.as_ref(), i)?;
                for k in 0..PARAMS_PER_BODY {
                    x[idx[k]] = q[k];
                }
            }
        }
        for &j in &self.nonnegative {
            if x[j] <= ACCEPT_MARGIN * scale(j) {
                x[j] = START_MARGIN * scale(j);
            }
        }
        if barrier.strictly_feasible(&x) {
            Ok((x, false))
        } else {
            Err(numerical(
                "start",
                "the repaired prior is not strictly feasible",
            ))
        }
    }
}
