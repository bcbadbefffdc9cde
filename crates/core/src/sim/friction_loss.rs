//! Coulomb friction of one implicit step as a friction-loss problem (docs/PLANT.md).
//!
//! With the mass matrix and the bias frozen over a step of size `h` and the viscous damping
//! already implicit, the velocity after the step, `w`, solves the backward-Euler inclusion
//!
//! ```text
//!     A (w - v*) ∈ -h Fc ⊙ ∂|w|,        A = M(q) + h D  (symmetric positive definite),
//! ```
//!
//! where `v*` is the velocity the step would reach without Coulomb friction and `∂|w_i|` is
//! `{sign(w_i)}` for `w_i != 0` and `[-1, 1]` at `w_i = 0`. It is the optimality condition of
//! the strictly convex problem
//!
//! ```text
//!     w = argmin  1/2 (u - v*)^T A (u - v*) + sum_i b_i |u_i|,      b_i = h Fc_i >= 0,
//! ```
//!
//! so `w` is unique, and the friction impulse `p = A (w - v*)` has `|p_i| <= b_i` (the box of
//! MuJoCo's friction-loss constraint) and does the work `p . w = -sum_i b_i |w_i| <= 0` on the
//! new velocity: friction only dissipates. A joint sticks (`w_i = 0` exactly) whenever the
//! impulse needed to hold it, given the others, is inside its box, so nothing chatters.
//!
//! Solved by coordinate descent in the `A`-metric: each coordinate in turn is minimised with
//! the others fixed, which is the soft-threshold `u_i = S(r_i, b_i) / A_ii`,
//! `r_i = A_ii u_i - [A (u - v*)]_i`, `S(r, b) = sign(r) max(|r| - b, 0)` (the primal
//! counterpart of projected Gauss-Seidel on the box-constrained dual; it converges for any
//! SPD `A`, Tseng 2001). Once the pattern of stuck joints and sliding signs stops changing
//! between sweeps, the pattern's linear system `A_FF w_F = (A v*)_F - b_F ⊙ s_F` (`F` the
//! sliding joints, `s` their signs, `w = 0` elsewhere) is solved directly and accepted if it
//! satisfies every optimality condition exactly: then `w` is the solution to rounding, not to
//! an iteration tolerance. Every buffer is allocated at construction.

use nalgebra::DMatrix;

/// Sweeps of coordinate descent before the last iterate is returned as it is. The pattern
/// of a problem with `n` joints is found in a few sweeps (each sweep is exact for the joints
/// that decouple); the cap only bounds the work of a pathological step.
pub const MAX_SWEEPS: usize = 200;

/// How one solve ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Coordinate-descent sweeps done.
    pub sweeps: usize,
    /// The solution satisfies the optimality conditions exactly (the pattern's linear system
    /// was verified, or a sweep changed nothing).
    pub exact: bool,
}

/// Workspace of the friction-loss problem for `n` joints.
#[derive(Clone, Debug)]
pub struct FrictionLoss {
    /// `A v*`.
    y: Vec<f64>,
    /// Pattern of the last two sweeps: -1, 0 (stuck) or +1.
    pattern: Vec<i8>,
    /// Indices of the sliding (or frictionless) joints.
    free: Vec<usize>,
    /// Row-major `k x k` factor of `A_FF` and the reduced solution.
    factor: Vec<f64>,
    reduced: Vec<f64>,
}

#[inline]
fn soft_threshold(r: f64, b: f64) -> f64 {
    if r > b {
        r - b
    } else if r < -b {
        r + b
    } else {
        0.0
    }
}

#[inline]
fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

impl FrictionLoss {
    pub fn new(n: usize) -> Self {
        Self {
            y: vec![0.0; n],
            pattern: vec![0; n],
            free: Vec::with_capacity(n),
            factor: vec![0.0; n * n],
            reduced: vec![0.0; n],
        }
    }

    /// Number of joints this workspace was made for.
    pub fn dim(&self) -> usize {
        self.y.len()
    }

    /// Solves the problem for `A = a` (symmetric positive definite, both triangles read),
    /// `v* = vstar` and `b` (`>= 0`), writing `w`. Slices must have [`FrictionLoss::dim`]
    /// entries (the caller, [`super::implicit::ImplicitEuler`], checks them).
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        vstar: &[f64],
        b: &[f64],
        w: &mut [f64],
    ) -> SolveStats {
        let n = self.dim();
        let ad = a.as_slice(); // column-major, symmetric: (i, j) at i + j n
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += ad[i + j * n] * vstar[j];
            }
            self.y[i] = s;
            w[i] = vstar[i];
        }
        // No pattern yet (2 is none of -1, 0, 1): the result depends on this problem only.
        self.pattern.iter_mut().for_each(|p| *p = 2);
        let mut stats = SolveStats::default();
        for sweep in 1..=MAX_SWEEPS {
            stats.sweeps = sweep;
            let mut changed = false;
            let mut same_pattern = true;
            for i in 0..n {
                // Gradient of the quadratic part at the current iterate, row i.
                let mut g = 0.0;
                for j in 0..n {
                    g += ad[i + j * n] * (w[j] - vstar[j]);
                }
                let aii = ad[i + i * n];
                let new = soft_threshold(aii * w[i] - g, b[i]) / aii;
                changed |= new != w[i];
                w[i] = new;
                let p = sign(new);
                same_pattern &= p == self.pattern[i];
                self.pattern[i] = p;
            }
            if !changed {
                // A fixed point of every coordinate minimisation: optimal.
                stats.exact = true;
                return stats;
            }
            if same_pattern && self.polish(a, b, w) {
                stats.exact = true;
                return stats;
            }
        }
        stats
    }

    /// Solves the current pattern's linear system and writes it into `w` if it satisfies
    /// the optimality conditions; returns whether it did.
    fn polish(&mut self, a: &DMatrix<f64>, b: &[f64], w: &mut [f64]) -> bool {
        let n = self.dim();
        let ad = a.as_slice();
        self.free.clear();
        for i in 0..n {
            if b[i] == 0.0 || self.pattern[i] != 0 {
                self.free.push(i);
            }
        }
        let k = self.free.len();
        // Right-hand side (A v*)_F - b_F s_F and the factor of A_FF (row-major, lower).
        for (r, &i) in self.free.iter().enumerate() {
            self.reduced[r] = self.y[i] - b[i] * f64::from(self.pattern[i]);
            for (c, &j) in self.free.iter().enumerate().take(r + 1) {
                self.factor[r * k + c] = ad[i + j * n];
            }
        }
        if !cholesky_packed(&mut self.factor[..k * k], k) {
            return false;
        }
        solve_packed(&self.factor[..k * k], k, &mut self.reduced[..k]);
        // Sliding joints keep their signs ...
        for (r, &i) in self.free.iter().enumerate() {
            if b[i] > 0.0 && sign(self.reduced[r]) != self.pattern[i] {
                return false;
            }
        }
        // ... and the impulse holding each stuck joint is inside its box.
        let mut r = 0;
        for i in 0..n {
            if r < k && self.free[r] == i {
                r += 1;
                continue;
            }
            let mut g = -self.y[i];
            for (c, &j) in self.free.iter().enumerate() {
                g += ad[i + j * n] * self.reduced[c];
            }
            if g.abs() > b[i] {
                return false;
            }
        }
        w.iter_mut().for_each(|x| *x = 0.0);
        for (r, &i) in self.free.iter().enumerate() {
            w[i] = self.reduced[r];
        }
        true
    }
}

/// Cholesky factor of a row-major `k x k` symmetric matrix given by its lower triangle, in
/// place; false when a pivot is not positive.
fn cholesky_packed(l: &mut [f64], k: usize) -> bool {
    for j in 0..k {
        let mut p = l[j * k + j];
        for c in 0..j {
            p -= l[j * k + c] * l[j * k + c];
        }
        if !(p > 0.0 && p.is_finite()) {
            return false;
        }
        let d = p.sqrt();
        l[j * k + j] = d;
        for r in j + 1..k {
            let mut s = l[r * k + j];
            for c in 0..j {
                s -= l[r * k + c] * l[j * k + c];
            }
            l[r * k + j] = s / d;
        }
    }
    true
}

/// Solves `L L^T x = b` in place with the factor of [`cholesky_packed`].
fn solve_packed(l: &[f64], k: usize, b: &mut [f64]) {
    for r in 0..k {
        let mut s = b[r];
        for c in 0..r {
            s -= l[r * k + c] * b[c];
        }
        b[r] = s / l[r * k + r];
    }
    for r in (0..k).rev() {
        let mut s = b[r];
        for c in r + 1..k {
            s -= l[c * k + r] * b[c];
        }
        b[r] = s / l[r * k + r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let m = DMatrix::from_fn(n, n, |_, _| next());
        &m * m.transpose() + DMatrix::from_diagonal_element(n, n, 0.05)
    }

    fn objective(a: &DMatrix<f64>, vstar: &[f64], b: &[f64], u: &[f64]) -> f64 {
        let d = nalgebra::DVector::from_fn(u.len(), |i, _| u[i] - vstar[i]);
        0.5 * (d.transpose() * a * &d)[0] + u.iter().zip(b).map(|(x, b)| b * x.abs()).sum::<f64>()
    }

    #[test]
    fn one_joint_is_the_closed_form() {
        let a = DMatrix::from_element(1, 1, 2.0);
        let mut fl = FrictionLoss::new(1);
        let mut w = [0.0];
        // |A v*| = 3 > b = 1: slides, w = (A v* - b) / A (one sweep, exact; the second
        // changes nothing).
        let st = fl.solve(&a, &[1.5], &[1.0], &mut w);
        assert_eq!(w[0], 1.0);
        assert_eq!((st.sweeps, st.exact), (2, true));
        // |A v*| = 1.6 <= b = 2: sticks exactly.
        fl.solve(&a, &[-0.8], &[2.0], &mut w);
        assert_eq!(w[0], 0.0);
    }

    #[test]
    fn coupled_joints_satisfy_the_optimality_conditions_and_minimise() {
        for seed in 0..40u64 {
            let n = 2 + (seed % 6) as usize;
            let a = spd(n, seed);
            let vstar: Vec<f64> = (0..n)
                .map(|i| ((seed + i as u64) % 7) as f64 * 0.3 - 0.9)
                .collect();
            let b: Vec<f64> = (0..n)
                .map(|i| [0.0, 0.05, 0.2, 0.6][(i + seed as usize) % 4])
                .collect();
            let mut fl = FrictionLoss::new(n);
            let mut w = vec![0.0; n];
            let st = fl.solve(&a, &vstar, &b, &mut w);
            assert!(st.exact, "seed {seed}: {st:?}");
            // KKT: p = A (w - v*); sliding p_i = -b_i sign(w_i), stuck |p_i| <= b_i.
            let d = nalgebra::DVector::from_fn(n, |i, _| w[i] - vstar[i]);
            let p = &a * d;
            let scale = a.amax() * vstar.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for i in 0..n {
                if w[i] != 0.0 {
                    assert!(
                        (p[i] + b[i] * w[i].signum()).abs() <= 1e-12 * scale,
                        "seed {seed} {i}"
                    );
                } else {
                    assert!(p[i].abs() <= b[i] * (1.0 + 1e-12), "seed {seed} {i}");
                }
            }
            // Friction does non-positive work on the new velocity (the joints with friction;
            // the others' impulses are zero to rounding).
            let work: f64 = (0..n).filter(|&i| b[i] > 0.0).map(|i| p[i] * w[i]).sum();
            assert!(work <= 0.0, "seed {seed}: {work}");
            // No coordinate perturbation lowers the objective.
            let f0 = objective(&a, &vstar, &b, &w);
            for i in 0..n {
                for delta in [1e-6, -1e-6] {
                    let mut u = w.clone();
                    u[i] += delta;
                    assert!(
                        objective(&a, &vstar, &b, &u) >= f0 - 1e-15,
                        "seed {seed} {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn frictionless_joints_get_the_plain_solution() {
        let a = spd(4, 3);
        let vstar = [0.3, -0.2, 0.1, 0.4];
        let mut fl = FrictionLoss::new(4);
        let mut w = [0.0; 4];
        let st = fl.solve(&a, &vstar, &[0.0; 4], &mut w);
        assert!(st.exact);
        for i in 0..4 {
            assert!(
                (w[i] - vstar[i]).abs() < 1e-14,
                "{i}: {} vs {}",
                w[i],
                vstar[i]
            );
        }
    }
}
