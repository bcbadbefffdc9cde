//! Physically consistent batch least squares (Wensing, Kim, Slotine 2017, "Linear matrix
//! inequalities for physically consistent inertial parameter identification").
//!
//! The problem, convex:
//!
//! `minimize f(x) = 1/2 ||A x - b||^2 + 1/2 rho ||x - x_0||_D^2`
//!
//! subject to `J(x[body_i]) >= 0` (the 4 x 4 pseudo-inertia of
//! [`crate::estimation::consistency::pseudo_inertia`] positive semi-definite) for every listed
//! body and `x_j >= 0` for every listed index (friction coefficients, say). `D` is diagonal
//! and `rho >= 0`; a tiny `rho` makes the null space of `A` well posed: a direction the data
//! do not see goes to the prior.
//!
//! No SDP crate: the ones with semi-definite cones need a system BLAS/LAPACK. The solver is a
//! primal log-barrier interior-point method (Boyd and Vandenberghe, ch. 11), dense, on
//! nalgebra:
//!
//! - **Normal equations once.** `G = A^T A`, `A^T b` and `||b||^2` are formed at the start (one
//!   pass over `A`, a `p x p` result; `m` may be `10^6`); every iteration works with `p`-sized
//!   quantities only. `f` and its gradient `H x - g` (`H = G + rho D`, `g = A^T b + rho D x_0`)
//!   come from them; the returned [`ConsistentFit::objective`] alone is recomputed from `A`
//!   (once), free of the cancellation of the normal-equation form.
//! - **Barrier.** `phi(x) = -sum_i log det J_i(x) - sum_j log x_j`, self-concordant, with
//!   `nu = 4 (bodies) + 1 (nonnegatives)`. `J` is linear in the ten parameters, `J = sum_k x_k
//!   E_k` with constant `E_k` (the pseudo-inertia of the `k`-th unit vector), so with `W = J^-1`
//!   the gradient is `-tr(W E_k)` and the Hessian `tr(W E_k W E_l)` (positive definite on the
//!   block: `x -> J` is a bijection of `R^10` onto the symmetric 4 x 4 matrices).
//! - **Centering.** `minimize t f(x) + phi(x)` by damped Newton. The Newton system is
//!   scaled by its diagonal (Jacobi; the parameters span kg to kg m^2 and `t` grows to
//!   `10^10` and more) and factored by Cholesky; a failure is [`IdentError::Numerical`] (the
//!   Hessian is not positive definite: a parameter neither the data, the prior nor a
//!   constraint determines). Centering ends at a Newton decrement `lambda^2 / 2 <= 1e-12`,
//!   or four steps after `lambda^2 / 2 <= 1e-6` (the quadratic phase, which in exact arithmetic
//!   needs two; what stays is the rounding floor of `J` near an active constraint: `Sigma =
//!   tr(I)/2 - I` cancels); at most [`MAX_NEWTON_PER_CENTERING`] steps, else an error. (With
//!   `lambda <= 1.5e-3` the gap bound `nu / t` is off by a relative `O(lambda / sqrt(nu))`.)
//! - **Line search.** Backtracking (`beta = 1/2`, Armijo `alpha = 1/4`). The change of the
//!   barrier along `d` is exact: with `J = L L^T` and `mu_i` the eigenvalues of `L^-1 J(d)
//!   L^-T`, `log det J(x + s d) - log det J(x) = sum_i ln(1 + s mu_i)`, and `x_j + s d_j`
//!   gives `ln(1 + s d_j / x_j)`; `f`'s change is `t (s grad f . d + s^2/2 d^T H d)`. No
//!   difference of large numbers is formed, so the Armijo test stays meaningful at large `t`.
//!   A step is taken only if `1 + s mu_i > 0` for all `i` and a Cholesky of every
//!   `J(x + s d)` succeeds (every iterate strictly feasible).
//! - **Start** (strictly feasible, scale-aware). In order: the unconstrained minimiser
//!   `x_u = H^-1 g` if `H` is positive definite and `x_u` is strictly inside; else the prior if
//!   strictly inside; else the prior repaired block by block. "Strictly inside" for a body:
//!   with the body's mass `M = |m|` and length `L = sqrt(|tr Sigma| / M)` (its radius of
//!   gyration about the frame origin), the scaled `J_s = S J S`, `S = diag(1/L, 1/L, 1/L, 1)`
//!   (every entry in kg), has `lambda_min > 1e-6 lambda_max`. A body that is not is repaired
//!   by adding the consistent compact body `tau diag(L^2, L^2, L^2, 1)` (mass `tau` at the
//!   origin, second moment `tau L^2` about each axis: `m += tau`, `I_xx, I_yy, I_zz += 2 tau
//!   L^2`) with `tau = 0.1 max(lambda_max(J_s), M) - lambda_min(J_s)`, so `lambda_min` of the
//!   scaled start is a tenth of the body's own scale. `M` and `L` come from the prior's block,
//!   else from `x_u`'s, else 1 kg and 0.1 m. A nonnegative index keeps the prior if it
//!   exceeds `1e-6 s_j` and starts at `0.1 s_j` otherwise, `s_j = max(|x_0,j|, |x_u,j|)` (1 if
//!   both are zero).
//! - **Barrier parameter.** `t_0 = nu / max(f(x_start) - f_lb, target)` with the lower bound
//!   `f_lb = f(x_u)` (so `f(x_start) - f_lb = 1/2 (x_start - x_u)^T H (x_start - x_u)`,
//!   computed without cancellation) or `0` when `H` is singular: the first duality-gap
//!   estimate `nu / t_0` equals the known bound on the start's suboptimality. `t` then grows by
//!   `mu = 10` per centering (Boyd's usual range is 10 to 20; the Newton steps per centering
//!   stay in the tens).
//! - **Stopping.** After a centering, `x` is (to the centering accuracy) `x*(t)`, and
//!   `f(x) - p* <= nu / t` ([`ConsistentFit::gap_bound`]). Stop when `nu / t <= max(tolerance
//!   f(x), eps^2 f(0))`: a relative gap when the fit leaves a residual, and, when the data are
//!   fitted exactly (`f* ~ 0`), a floor `eps^2 f(0)` with `f(0) = 1/2 ||b||^2 + 1/2 rho
//!   ||x_0||_D^2` the objective of the zero parameters: a residual `||A (x - x*)||` at the
//!   rounding level `eps ||b||`. (The gradient is `H (x - x_u)`, `x_u` the unconstrained
//!   optimum, so it carries no cancellation of `||b||`-sized terms; not `tolerance max(1, f)`:
//!   the `1` would carry the units of `f`.)
//!
//! The problem is convex and the barrier method converges to its global optimum: the result is
//! within `gap_bound` of the optimal objective. The dual certificate: `Z_i = J_i^-1 / t`
//! (positive definite) and `lambda_j = 1 / (t x_j)` satisfy stationarity `grad f(x) = sum_k
//! E_k-contractions of Z_i + lambda` up to the centering residual, with `tr(Z_i J_i) = 4 / t`.
//! Corrected by the last Newton step `dx` (`Z_i = (W - W J(dx) W) / t`, `lambda_j = (1 - dx_j
//! / x_j) / (t x_j)`, still positive semi-definite for a decrement below 1) they make `x + dx`
//! exactly stationary for the Lagrangian, and the weak-duality gap they certify is `nu / t`
//! up to `O(lambda)` (the tests compute it independently of the solver).
//!
//! Deterministic: no randomness, no threads, fixed iteration order; two solves of one problem
//! give bit-identical results.

use nalgebra::{DMatrix, DVector};

use super::IdentError;
use crate::estimation::consistency::pseudo_inertia;
use crate::model::PARAMS_PER_BODY;

use barrier::{eigen_range, unit_pseudo_inertias, Barrier};
use normal::Normal;

mod barrier;
mod normal;

/// Barrier parameter growth per centering.
pub const MU: f64 = 10.0;
/// Newton steps one centering may take.
pub const MAX_NEWTON_PER_CENTERING: usize = 100;
/// Centerings (barrier parameters) the solve may take.
pub const MAX_CENTERINGS: usize = 100;

/// A physically consistent least-squares problem (module doc). Units: `x` in the parameters'
/// SI units (kg, kg m, kg m^2 for a body; friction and offsets in theirs), `b` in the
/// measurements' (N m for joint torques), `A` in `b`'s per `x`'s.
#[derive(Clone, Debug)]
pub struct ConsistentProblem<'a> {
    /// The stacked regressor, `m x p` (`m` samples, `p` parameters; `m` may be 0 when the
    /// prior alone determines `x`).
    pub a: &'a DMatrix<f64>,
    /// The stacked measurements, length `m`.
    pub b: &'a DVector<f64>,
    /// Each body's ten parameters as indices into `x`, in Pinocchio order (`m, mc_x, mc_y,
    /// mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz` about the body frame's origin); its
    /// pseudo-inertia is constrained positive semi-definite. Indices are distinct across all
    /// bodies. May be empty.
    pub bodies: Vec<[usize; PARAMS_PER_BODY]>,
    /// Indices of `x` constrained `>= 0` (friction coefficients, say); distinct and in no
    /// body (a body's pseudo-inertia already constrains its parameters). May be empty.
    pub nonnegative: Vec<usize>,
    /// The prior `x_0`, length `p`, in `x`'s units; need not be consistent.
    pub prior: &'a DVector<f64>,
    /// `rho >= 0`, the prior's weight: `rho D` has the units of `A^T A` (`b`'s squared per
    /// `x`'s squared). A tiny value (say `1e-9` of `A^T A`'s mean diagonal) settles the
    /// directions `A` does not see at the prior without moving the identified ones.
    pub prior_weight: f64,
    /// The diagonal of `D` (length `p`, entries finite and `>= 0`); `None` is the identity.
    pub prior_scale: Option<&'a DVector<f64>>,
}

/// The result of [`ConsistentProblem::solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct ConsistentFit {
    /// The parameters, strictly feasible (every `J_i` positive definite, every nonnegative
    /// entry `> 0`), in `x`'s units.
    pub x: DVector<f64>,
    /// `f(x) = 1/2 ||A x - b||^2 + 1/2 rho ||x - x_0||_D^2`, in `b`'s units squared,
    /// computed from `A` directly.
    pub objective: f64,
    /// `nu / t` at the end, `nu = 4 (bodies) + 1 (nonnegatives)`: an upper bound of
    /// `objective - optimum` (exact for exact centering; the final centering leaves a Newton
    /// decrement `lambda^2 / 2 <= 1e-6`, typically `<= 1e-12`, which changes the bound by a
    /// relative `O(lambda / sqrt(nu))` at most), `b`'s units squared. `0` without constraints.
    pub gap_bound: f64,
    /// Newton steps taken over all centerings.
    pub newton_steps: usize,
    /// The smallest eigenvalue of each body's `J` at `x` (`> 0`), in `J`'s mixed units (kg
    /// m^2 for the second-moment block, kg for the mass; for sub-metre bodies the former).
    pub min_eigenvalue: Vec<f64>,
}

fn config(
    field: impl Into<String>,
    value: impl ToString,
    expected: impl Into<String>,
) -> IdentError {
    IdentError::Config {
        field: field.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

fn numerical(what: impl Into<String>, why: impl Into<String>) -> IdentError {
    IdentError::Numerical {
        what: what.into(),
        why: why.into(),
    }
}

fn gather(x: &DVector<f64>, idx: &[usize; PARAMS_PER_BODY]) -> [f64; PARAMS_PER_BODY] {
    std::array::from_fn(|k| x[idx[k]])
}

impl ConsistentProblem<'_> {
    fn validate(&self, tolerance: f64) -> Result<(), IdentError> {
        if !(tolerance.is_finite() && (f64::EPSILON..1.0).contains(&tolerance)) {
            return Err(config(
                "tolerance",
                tolerance,
                "a relative gap in [2.2e-16, 1)",
            ));
        }
        if !(self.prior_weight.is_finite() && self.prior_weight >= 0.0) {
            return Err(config(
                "prior_weight",
                self.prior_weight,
                "a finite weight >= 0",
            ));
        }
        let (m, p) = self.a.shape();
        if p == 0 {
            return Err(IdentError::Length {
                what: "a (columns)".into(),
                got: 0,
                expected: "at least one parameter".into(),
            });
        }
        let length = |what: &str, got: usize, expected: usize, of: &str| {
            if got == expected {
                Ok(())
            } else {
                Err(IdentError::Length {
                    what: what.into(),
                    got,
                    expected: format!("{expected} ({of})"),
                })
            }
        };
        length("b", self.b.len(), m, "the rows of a")?;
        length("prior", self.prior.len(), p, "the columns of a")?;
        if let Some(d) = self.prior_scale {
            length("prior_scale", d.len(), p, "the columns of a")?;
            if let Some(k) = d.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(config(
                    format!("prior_scale[{k}]"),
                    d[k],
                    "a finite scale >= 0",
                ));
            }
        }
        if let Some(i) = self.a.iter().position(|v| !v.is_finite()) {
            return Err(config(
                format!("a[({}, {})]", i % m, i / m),
                self.a[i],
                "finite entries",
            ));
        }
        for (name, v) in [("b", self.b), ("prior", self.prior)] {
            if let Some(k) = v.iter().position(|v| !v.is_finite()) {
                return Err(config(format!("{name}[{k}]"), v[k], "finite entries"));
            }
        }
        let mut used = vec![false; p];
        for (i, idx) in self.bodies.iter().enumerate() {
            for (k, &j) in idx.iter().enumerate() {
                if j >= p {
                    return Err(config(
                        format!("bodies[{i}][{k}]"),
                        j,
                        format!("an index < {p} (the columns of a)"),
                    ));
                }
                if std::mem::replace(&mut used[j], true) {
                    return Err(config(
                        format!("bodies[{i}][{k}]"),
                        j,
                        "an index no other body parameter uses",
                    ));
                }
            }
        }
        for (k, &j) in self.nonnegative.iter().enumerate() {
            if j >= p {
                return Err(config(
                    format!("nonnegative[{k}]"),
                    j,
                    format!("an index < {p} (the columns of a)"),
                ));
            }
            if std::mem::replace(&mut used[j], true) {
                return Err(config(
                    format!("nonnegative[{k}]"),
                    j,
                    "an index listed once and in no body (a body's pseudo-inertia already constrains it)",
                ));
            }
        }
        Ok(())
    }

    /// Solves the problem to the relative gap `tolerance` (module doc: the stopping rule);
    /// `tolerance` in `[f64::EPSILON, 1)`, e.g. `1e-10`.
    pub fn solve(&self, tolerance: f64) -> Result<ConsistentFit, IdentError> {
        self.validate(tolerance)?;
        let normal = Normal::new(self);
        if !(normal.gram.iter().all(|v| v.is_finite()) && normal.lin.iter().all(|v| v.is_finite()))
        {
            return Err(config(
                "a, b",
                "entries whose products overflow",
                "magnitudes below ~1e150",
            ));
        }
        let barrier = Barrier {
            bodies: &self.bodies,
            nonnegative: &self.nonnegative,
            e: unit_pseudo_inertias(),
        };
        let nu = barrier.nu();
        let f_ref = normal.objective(&DVector::zeros(self.prior.len()), self.prior);
        if !(f_ref > 0.0 && f_ref.is_finite()) {
            return Err(config(
                "b",
                format!("f(0) = {f_ref} (b and rho ||x_0||_D all zero, or overflowing)"),
                "data or a weighted prior that give the objective a scale",
            ));
        }
        let target = |f: f64| (tolerance * f).max(f64::EPSILON * f64::EPSILON * f_ref);

        let x_u = normal.unconstrained();
        let (mut x, at_unconstrained) = self.start(x_u.as_ref(), &barrier)?;
        let f0 = normal.objective(&x, self.prior);
        let gap0 = match (&x_u, at_unconstrained) {
            (_, true) => 0.0,
            (Some(xu), false) => {
                let dx = &x - xu;
                0.5 * dx.dot(&(&normal.hess * &dx))
            }
            (None, false) => f0,
        };
        let mut t = nu.max(1.0) / gap0.max(target(f0));
        let mut newton_steps = 0;
        let mut centerings = 0;
        loop {
            if !(t.is_finite() && t > 0.0) {
                return Err(numerical(
                    "barrier parameter",
                    format!("t = {t} is not a finite positive number"),
                ));
            }
            self.center(
                &normal,
                x_u.as_ref(),
                &barrier,
                &mut x,
                t,
                &mut newton_steps,
            )?;
            centerings += 1;
            if nu / t <= target(normal.objective(&x, self.prior)) {
                break;
            }
            if centerings >= MAX_CENTERINGS {
                return Err(numerical(
                    "barrier method",
                    format!(
                        "gap nu / t = {} not below the target after {MAX_CENTERINGS} centerings",
                        nu / t
                    ),
                ));
            }
            t *= MU;
        }

        let r = self.a * &x - self.b;
        let dx = &x - self.prior;
        let objective = 0.5 * r.norm_squared() + 0.5 * dx.dot(&normal.rho_d.component_mul(&dx));
        let min_eigenvalue = self
            .bodies
            .iter()
            .map(|idx| eigen_range(&pseudo_inertia(&gather(&x, idx))).0)
            .collect();
        Ok(ConsistentFit {
            x,
            objective,
            gap_bound: nu / t,
            newton_steps,
            min_eigenvalue,
        })
    }
}

#[cfg(test)]
mod test_util;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_kkt;
