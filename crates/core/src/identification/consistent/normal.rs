//! The normal equations of [`super`]'s objective, the Jacobi-scaled Newton system and the
//! damped-Newton centering with its exact backtracking line search. "Module doc" below is
//! [`super`]'s.

use nalgebra::{Cholesky, DMatrix, DVector};

use super::barrier::Barrier;
use super::{numerical, ConsistentProblem, IdentError, MAX_NEWTON_PER_CENTERING};

/// Armijo fraction of the predicted decrease a step must achieve.
const ARMIJO: f64 = 0.25;
/// Backtracking factor.
const BACKTRACK: f64 = 0.5;
/// Halvings before the line search gives up (`2^-80`: far below any useful step).
const MAX_HALVINGS: usize = 80;
/// Centering is done at `lambda^2 / 2` below this.
const NEWTON_TOL: f64 = 1e-12;
/// Below this `lambda^2 / 2` (`lambda < 1.5e-3`), Newton is in its quadratic phase: at most
/// [`POLISH_STEPS`] more steps are taken towards [`NEWTON_TOL`], after which what is left is
/// rounding (the pseudo-inertia's `Sigma = tr(I)/2 - I` cancels near an active triangle
/// inequality, so `J`'s small eigenvalue carries an error of `eps ||I||`).
const STALL_TOL: f64 = 1e-6;
/// Newton steps past [`STALL_TOL`] (exact arithmetic needs two: `1e-6 -> 1e-12 -> 1e-24`).
const POLISH_STEPS: usize = 4;
/// Rows of `A` per block of the normal equations (a block's transpose is at most
/// `GRAM_BLOCK p` numbers: 3.3 MB for `p = 100`).
const GRAM_BLOCK: usize = 4096;

/// The normal equations and the objective's pieces.
pub(super) struct Normal {
    /// `A^T A`.
    pub(super) gram: DMatrix<f64>,
    /// `A^T b`.
    atb: DVector<f64>,
    /// `||b||^2 / 2`.
    half_btb: f64,
    /// `H = A^T A + rho D`.
    pub(super) hess: DMatrix<f64>,
    /// `g = A^T b + rho D x_0`.
    pub(super) lin: DVector<f64>,
    /// `rho D`'s diagonal.
    pub(super) rho_d: DVector<f64>,
}

impl Normal {
    pub(super) fn new(pb: &ConsistentProblem<'_>) -> Self {
        let (m, p) = pb.a.shape();
        let mut gram = DMatrix::zeros(p, p);
        // Blocks of rows: each block's transpose (at most GRAM_BLOCK x p) times the block by
        // nalgebra's GEMM, accumulated; one pass over A, no m-sized copy. (Not A^T as a
        // strided view of A's storage: nalgebra's small-matrix fallback of `gemm` corrupted
        // memory with a row stride != 1 in a test with p = 4.)
        let mut r0 = 0;
        while r0 < m {
            let rows = GRAM_BLOCK.min(m - r0);
            let block = pb.a.rows(r0, rows);
            let block_t = block.transpose();
            gram.gemm(1.0, &block_t, &block, 1.0);
            r0 += rows;
        }
        for c in 0..p {
            for r in 0..c {
                let v = 0.5 * (gram[(r, c)] + gram[(c, r)]);
                gram[(r, c)] = v;
                gram[(c, r)] = v;
            }
        }
        let atb = pb.a.tr_mul(pb.b);
        let half_btb = 0.5 * pb.b.norm_squared();
        let rho_d = match pb.prior_scale {
            Some(d) => d * pb.prior_weight,
            None => DVector::from_element(p, pb.prior_weight),
        };
        let mut hess = gram.clone();
        for k in 0..p {
            hess[(k, k)] += rho_d[k];
        }
        let lin = &atb + rho_d.component_mul(pb.prior);
        Self {
            gram,
            atb,
            half_btb,
            hess,
            lin,
            rho_d,
        }
    }

    /// `f(x)` from the normal equations (the data term clipped at 0 against rounding).
    pub(super) fn objective(&self, x: &DVector<f64>, prior: &DVector<f64>) -> f64 {
        let data = 0.5 * x.dot(&(&self.gram * x)) - self.atb.dot(x) + self.half_btb;
        let dx = x - prior;
        data.max(0.0) + 0.5 * dx.dot(&self.rho_d.component_mul(&dx))
    }

    /// `H^-1 g` if `H` is positive definite (Jacobi-scaled Cholesky).
    pub(super) fn unconstrained(&self) -> Option<DVector<f64>> {
        newton_direction(self.hess.clone(), &(-&self.lin)).ok()
    }
}

/// `-H^-1 grad` by a Cholesky of the Jacobi-scaled `H`.
fn newton_direction(mut h: DMatrix<f64>, grad: &DVector<f64>) -> Result<DVector<f64>, IdentError> {
    let n = h.nrows();
    let mut s = DVector::zeros(n);
    for k in 0..n {
        let hk = h[(k, k)];
        if !(hk > 0.0 && hk.is_finite()) {
            return Err(numerical(
                "barrier Newton system",
                format!(
                    "parameter {k} has Hessian diagonal {hk}: neither the data (its column of \
                     a is zero), the prior (weight 0) nor a constraint determines it"
                ),
            ));
        }
        s[k] = 1.0 / hk.sqrt();
    }
    for c in 0..n {
        for r in 0..n {
            h[(r, c)] *= s[r] * s[c];
        }
    }
    let chol = Cholesky::new(h).ok_or_else(|| {
        numerical(
            "barrier Newton system",
            "the Hessian t H + barrier Hessian is not positive definite (Cholesky failed); a \
             combination of parameters is determined by neither the data, the prior nor a \
             constraint: give prior_weight > 0",
        )
    })?;
    let y = chol.solve(&(-grad.component_mul(&s)));
    if y.iter().all(|v| v.is_finite()) {
        Ok(y.component_mul(&s))
    } else {
        Err(numerical(
            "barrier Newton system",
            "the Newton step is not finite",
        ))
    }
}

impl ConsistentProblem<'_> {
    /// Damped Newton on `t f + phi` from the strictly feasible `x` (module doc).
    pub(super) fn center(
        &self,
        normal: &Normal,
        x_u: Option<&DVector<f64>>,
        barrier: &Barrier<'_>,
        x: &mut DVector<f64>,
        t: f64,
        steps: &mut usize,
    ) -> Result<(), IdentError> {
        let mut polish = 0;
        for _ in 0..MAX_NEWTON_PER_CENTERING {
            // `H (x - x_u)` rather than `H x - g`: the two terms of the latter cancel near the
            // optimum, and their rounding (eps ||H|| ||x||, huge for precise data) would be
            // noise in the decrement that no Newton step removes.
            let grad_f = match x_u {
                Some(u) => &normal.hess * (&*x - u),
                None => &normal.hess * &*x - &normal.lin,
            };
            let mut grad = &grad_f * t;
            let mut hess = &normal.hess * t;
            barrier.add(x, &mut grad, &mut hess)?;
            let d = newton_direction(hess, &grad)?;
            let decrement = -grad.dot(&d);
            if !decrement.is_finite() {
                return Err(numerical(
                    "Newton decrement",
                    format!("not finite at t = {t}"),
                ));
            }
            let half = 0.5 * decrement;
            if half <= STALL_TOL {
                polish += 1;
            }
            if half <= NEWTON_TOL || polish > POLISH_STEPS {
                return Ok(());
            }

            let slope = grad_f.dot(&d);
            let curvature = d.dot(&(&normal.hess * &d));
            let ratios = barrier.ratios(x, &d)?;
            let s_max = ratios
                .iter()
                .filter(|r| **r < 0.0)
                .fold(f64::INFINITY, |a, r| a.min(-1.0 / r));
            let mut s = 1.0;
            let mut accepted = false;
            for _ in 0..MAX_HALVINGS {
                if s < s_max {
                    let d_phi: f64 = ratios.iter().map(|r| -(s * r).ln_1p()).sum();
                    let d_total = t * (s * slope + 0.5 * s * s * curvature) + d_phi;
                    if d_total <= -ARMIJO * s * decrement {
                        let candidate = &*x + &d * s;
                        if barrier.strictly_feasible(&candidate) {
                            *x = candidate;
                            accepted = true;
                            break;
                        }
                    }
                }
                s *= BACKTRACK;
            }
            if !accepted {
                if half <= STALL_TOL {
                    return Ok(()); // rounding floor: no representable decrease is left
                }
                return Err(numerical(
                    "barrier line search",
                    format!(
                        "no step with Armijo decrease after {MAX_HALVINGS} halvings at t = {t} \
                         (Newton decrement^2 / 2 = {half})"
                    ),
                ));
            }
            *steps += 1;
        }
        Err(numerical(
            "Newton centering",
            format!("did not converge in {MAX_NEWTON_PER_CENTERING} steps at t = {t}"),
        ))
    }
}
