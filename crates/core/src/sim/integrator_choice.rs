//! Which integrator a plant needs at a step size `h`: RK4 where it is the more accurate, the
//! implicit step ([`super::implicit`]) where the joints' damping or friction is too stiff
//! for it (docs/PLANT.md).
//!
//! On a decaying mode `x' = -lambda x` one RK4 step multiplies `x` by
//! `R(z) = 1 - z + z^2/2 - z^3/6 + z^4/24`, `z = h lambda`, the implicit step by `1 / (1 + z)`,
//! the exact flow by `e^-z`. `R(2) = 1/3 = 1 / (1 + 2)`: the two meet at `z = 2`; below, RK4
//! is the closer to `e^-z` (its error is `z^5 / 120` against `z^2 / 2`), above, the implicit
//! step is, and from `z = 2.785` RK4 is unstable. The plant's stiffest damping mode is the
//! largest eigenvalue of `M(q)^-1 D` (`D` the viscous coefficients, `M` with the armature).
//! Coulomb friction `Fc sign(qd)` jumps by `2 Fc` at `qd = 0`: its stiffness there is
//! unbounded, so an explicit scheme cannot hold a stuck joint (it chatters about zero by
//! `h Fc (M^-1)_ii` each step) and any Coulomb friction selects the implicit step.

use nalgebra::DMatrix;

use crate::dynamics::crba::{crba, CrbaWs};
use crate::dynamics::DynError;
use crate::model::Model;

/// `h lambda` below which RK4 is the more accurate on a damping mode (`R(2) = 1/(1 + 2)`).
pub const RK4_DAMPING_LIMIT: f64 = 2.0;
/// `h lambda` beyond which RK4 is unstable on a damping mode (the real root of `R(z) = 1`).
pub const RK4_STABILITY_LIMIT: f64 = 2.785293563405282;

/// The integrator a plant needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Needed {
    Rk4,
    Implicit,
}

/// The assessment of a plant at a step size.
#[derive(Clone, Debug, PartialEq)]
pub struct Assessment {
    /// `h` times the largest eigenvalue of `M(q)^-1 D` over the configurations given.
    pub h_lambda: f64,
    /// The first joint with Coulomb friction, if any.
    pub coulomb_joint: Option<usize>,
    pub needed: Needed,
}

impl Assessment {
    /// Why, in one line (for the resolved scenario's notes and logs).
    pub fn describe(&self, model: &Model) -> String {
        match (self.needed, self.coulomb_joint) {
            (Needed::Implicit, Some(j)) => format!(
                "implicit: joint '{}' has Coulomb friction (explicit steps cannot hold it stuck)",
                model.joints()[j].name
            ),
            (Needed::Implicit, None) => format!(
                "implicit: h lambda_max(M^-1 D) = {:.4} >= {RK4_DAMPING_LIMIT} (RK4 is the less accurate{})",
                self.h_lambda,
                if self.h_lambda >= RK4_STABILITY_LIMIT { " and unstable" } else { "" }
            ),
            (Needed::Rk4, _) => format!(
                "rk4: h lambda_max(M^-1 D) = {:.4} < {RK4_DAMPING_LIMIT} and no Coulomb friction",
                self.h_lambda
            ),
        }
    }
}

/// The largest eigenvalue of `M(q)^-1 D` (the fastest decay rate of the viscous damping
/// alone, 1/s), as that of the symmetric `D^1/2 M^-1 D^1/2`. Zero without damping.
pub fn damping_rate(model: &Model, ws: &mut CrbaWs, q: &[f64]) -> Result<f64, DynError> {
    let n = model.dof();
    let d: Vec<f64> = model.joints().iter().map(|j| j.friction.viscous).collect();
    if d.iter().all(|&x| x == 0.0) {
        return Ok(0.0);
    }
    let mut m = DMatrix::zeros(n, n);
    crba(model, ws, q, &mut m)?;
    let inv = m
        .clone()
        .cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| DynError::Singular {
            what: "damping rate: M(q)",
            joint: model.joints()[n - 1].name.clone(),
            value: m.determinant(),
        })?;
    let s = DMatrix::from_fn(n, n, |i, j| d[i].sqrt() * inv[(i, j)] * d[j].sqrt());
    if s.iter().any(|x| !x.is_finite()) {
        // The eigenvalue iteration would not end; the rate is unbounded.
        return Ok(f64::INFINITY);
    }
    Ok(s.symmetric_eigenvalues().max())
}

/// Assesses the plant at step size `h` over `configurations` (the initial one and where the
/// plant is expected to go, e.g. the reference's configuration at each control instant).
pub fn assess<'a>(
    model: &Model,
    h: f64,
    configurations: impl IntoIterator<Item = &'a [f64]>,
) -> Result<Assessment, DynError> {
    let coulomb_joint = model.joints().iter().position(|j| j.friction.coulomb > 0.0);
    let mut h_lambda = 0.0f64;
    if model.joints().iter().any(|j| j.friction.viscous > 0.0) {
        let mut ws = CrbaWs::new(model);
        for q in configurations {
            h_lambda = h_lambda.max(h * damping_rate(model, &mut ws, q)?);
        }
    }
    let needed = if coulomb_joint.is_some() || h_lambda >= RK4_DAMPING_LIMIT {
        Needed::Implicit
    } else {
        Needed::Rk4
    };
    Ok(Assessment {
        h_lambda,
        coulomb_joint,
        needed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rk4_factor(z: f64) -> f64 {
        1.0 - z + z * z / 2.0 - z.powi(3) / 6.0 + z.powi(4) / 24.0
    }

    #[test]
    fn the_limits_are_where_the_amplification_factors_say() {
        // R(2) = 1 - 2 + 2 - 4/3 + 2/3 = 1/3 (to the rounding of the sum).
        assert!((rk4_factor(RK4_DAMPING_LIMIT) - 1.0 / (1.0 + RK4_DAMPING_LIMIT)).abs() < 1e-15);
        assert!((rk4_factor(RK4_STABILITY_LIMIT) - 1.0).abs() < 1e-14);
        // Below the limit RK4 is the closer to the exact decay, above it the implicit step.
        for k in 1..200 {
            let z = k as f64 * 0.02;
            let e = (-z).exp();
            let rk4 = (rk4_factor(z) - e).abs();
            let implicit = (1.0 / (1.0 + z) - e).abs();
            if z < RK4_DAMPING_LIMIT - 1e-9 {
                assert!(rk4 < implicit, "z = {z}");
            } else if z > RK4_DAMPING_LIMIT + 1e-9 {
                assert!(rk4 > implicit, "z = {z}");
            }
        }
    }
}
