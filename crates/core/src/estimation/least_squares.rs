//! Recursive least squares with exponential and bounded-gain forgetting (Eqs. 5.19, 5.36-5.38).
//!
//! Continuous form (the thesis, ERRATA-corrected):
//! `d/dt theta = -Gamma W^T (W theta - y)`, `d/dt Gamma = lambda(t) Gamma - Gamma W^T W Gamma`,
//! with `lambda(t) = lambda0 (1 - ||Gamma|| / k0)` for bounded-gain forgetting.
//!
//! Discretisation (exact for the discrete cost): with `R = Gamma^-1`, one sample of `m` rows
//! `W` over a period `h` gives `R+ = a R + h W^T W` with `a = exp(-lambda_k h)`, i.e. `theta+`
//! minimises `sum_j a^(k-j) h |y_j - W_j theta|^2` plus the forgotten prior. In covariance
//! form (Woodbury): `G = Gamma W^T`, `S = (a / h) I + W G`,
//! `Gamma+ = (Gamma - G S^-1 G^T) / a`, `theta+ = theta - G S^-1 (W theta - y)`.
//! `S` is `m x m` (`m = 1` for the energy model, `n` for the torque model) and is solved by
//! Cholesky. `Gamma` is kept symmetric (only the lower triangle is computed, then mirrored).
//!
//! The norm in `lambda(t)` is the Frobenius norm, an upper bound of the spectral norm, so
//! `||Gamma||_2 <= ||Gamma||_F <= k0` whenever `lambda0 h <= 1` (checked at construction):
//! from `||Gamma||_F = k0 (1 - eps)` one step grows it by at most `exp(lambda0 eps h)`, and
//! `(1 - eps) exp(eps) <= 1`.

use nalgebra::DMatrix;

use crate::linalg::{cholesky_in_place, cholesky_solve_in_place, mirror_lower};
use crate::signals::ControlError;

/// How old data is forgotten.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Forgetting {
    /// Plain least squares: the gain only shrinks (no tracking of changes).
    None,
    /// Constant rate `lambda0` (1/s): winds up without excitation.
    Exponential { rate: f64 },
    /// `lambda(t) = lambda0 (1 - ||Gamma|| / k0)` (Eq. 5.38): forgets only while the gain is
    /// small, so `||Gamma|| <= k0`.
    BoundedGain { rate: f64, max_norm: f64 },
}

/// Gain configuration, fixed at construction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsGainConfig {
    /// `Gamma(0) = initial I`.
    pub initial: f64,
    pub forgetting: Forgetting,
}

/// The evolving gain of a least-squares estimator and its per-sample update.
#[derive(Clone, Debug)]
pub struct LeastSquares {
    cfg: LsGainConfig,
    gamma: DMatrix<f64>,
    /// `G = Gamma W^T` (p x m), then `H = G L^-T`.
    g: DMatrix<f64>,
    /// `W^T` (p x m, column-major).
    wt: Vec<f64>,
    /// RMS of the innovation `W theta - y` of the last sample, before its update.
    innovation: f64,
    /// The innovation `W theta - y` of the last sample per row (before its update).
    innovation_rows: Vec<f64>,
    /// `S` (m x m), factored in place.
    s: DMatrix<f64>,
    /// `S^-1 e` (m).
    z: Vec<f64>,
    /// `Gamma(0)` diagonal (all `cfg.initial` unless set).
    initial: Vec<f64>,
    /// Forgetting rate used in the last update.
    lambda: f64,
    norm: f64,
    /// Updates skipped because `S` was not positive definite.
    skipped: u64,
    restarts: u64,
}

impl LeastSquares {
    /// `p` parameters, `m` rows per sample.
    pub fn new(cfg: LsGainConfig, p: usize, m: usize) -> Result<Self, ControlError> {
        let bad = |field: &str, value: f64, expected: &str| {
            Err(ControlError::Config {
                field: field.into(),
                value: value.to_string(),
                expected: expected.into(),
            })
        };
        if !(cfg.initial.is_finite() && cfg.initial > 0.0) {
            return bad("gamma0", cfg.initial, "a finite number > 0");
        }
        match cfg.forgetting {
            Forgetting::None => {}
            Forgetting::Exponential { rate } => {
                if !(rate.is_finite() && rate > 0.0) {
                    return bad("lambda0", rate, "a forgetting rate > 0 (1/s)");
                }
            }
            Forgetting::BoundedGain { rate, max_norm } => {
                if !(rate.is_finite() && rate > 0.0) {
                    return bad("lambda0", rate, "a forgetting rate > 0 (1/s)");
                }
                if !(max_norm.is_finite() && max_norm > 0.0) {
                    return bad("k0", max_norm, "a gain bound > 0");
                }
                let f0 = cfg.initial * (p as f64).sqrt();
                if f0 > max_norm {
                    return bad(
                        "gamma0",
                        cfg.initial,
                        &format!(
                            "at most k0 / sqrt(p) = {} so that ||Gamma(0)||_F <= k0",
                            max_norm / (p as f64).sqrt()
                        ),
                    );
                }
            }
        }
        let mut s = Self {
            cfg,
            gamma: DMatrix::zeros(p, p),
            g: DMatrix::zeros(p, m),
            wt: vec![0.0; p * m],
            innovation: 0.0,
            innovation_rows: vec![0.0; m],
            s: DMatrix::zeros(m, m),
            z: vec![0.0; m],
            initial: vec![cfg.initial; p],
            lambda: 0.0,
            norm: 0.0,
            skipped: 0,
            restarts: 0,
        };
        s.reset();
        Ok(s)
    }

    /// Checks that one forgetting step cannot overshoot the bound: `lambda0 h <= 1`.
    pub fn check_period(&self, h: f64) -> Result<(), ControlError> {
        let rate = match self.cfg.forgetting {
            Forgetting::None => return Ok(()),
            Forgetting::Exponential { rate } | Forgetting::BoundedGain { rate, .. } => rate,
        };
        if rate * h > 1.0 {
            return Err(ControlError::Config {
                field: "lambda0".into(),
                value: rate.to_string(),
                expected: format!("<= 1 / period = {}", 1.0 / h),
            });
        }
        Ok(())
    }

    /// Sets a diagonal `Gamma(0)` (e.g. scaled to the parameters' sizes) and resets to it.
    pub fn set_initial_diagonal(&mut self, d: &[f64]) -> Result<(), ControlError> {
        let bad = d.iter().position(|x| !(x.is_finite() && *x > 0.0));
        if d.len() != self.initial.len() || bad.is_some() {
            return Err(ControlError::Config {
                field: format!("gamma0[{}]", bad.unwrap_or(0)),
                value: format!("{d:?}"),
                expected: format!("{} finite entries > 0", self.initial.len()),
            });
        }
        if let Forgetting::BoundedGain { max_norm, .. } = self.cfg.forgetting {
            let f0 = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            if f0 > max_norm {
                return Err(ControlError::Config {
                    field: "gamma0".into(),
                    value: format!("||Gamma(0)||_F = {f0}"),
                    expected: format!("<= k0 = {max_norm}"),
                });
            }
        }
        self.initial.copy_from_slice(d);
        self.reset();
        Ok(())
    }

    /// Round-off can only make `Gamma` lose definiteness through its diagonal first; if a
    /// diagonal entry is no longer positive (or not finite), the gain restarts at `Gamma(0)`
    /// and the event is counted in [`LeastSquares::restarts`].
    fn guard_definiteness(&mut self) {
        let p = self.gamma.nrows();
        let g = self.gamma.as_slice();
        let bad = (0..p).any(|i| {
            let d = g[i * (p + 1)];
            !(d.is_finite() && d > 0.0)
        });
        if bad {
            let (skipped, restarts) = (self.skipped, self.restarts);
            self.reset();
            self.skipped = skipped;
            self.restarts = restarts + 1;
        }
    }

    /// RMS of the innovation `W theta - y` of the last sample (before its update).
    pub fn innovation(&self) -> f64 {
        self.innovation
    }
    /// The innovation `W theta - y` of the last sample, per row (before its update).
    pub fn innovation_rows(&self) -> &[f64] {
        &self.innovation_rows
    }

    /// Times the gain restarted because round-off broke its definiteness.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// `Gamma = Gamma(0)`.
    pub fn reset(&mut self) {
        self.gamma.fill(0.0);
        for i in 0..self.initial.len() {
            self.gamma[(i, i)] = self.initial[i];
        }
        self.norm = frobenius(&self.gamma);
        self.lambda = 0.0;
        self.skipped = 0;
        self.restarts = 0;
    }
    /// Restarts the gain at `initial I` (e.g. when a change is detected).
    pub fn restart(&mut self) {
        let (skipped, restarts) = (self.skipped, self.restarts);
        self.reset();
        self.skipped = skipped;
        self.restarts = restarts;
    }

    pub fn gamma(&self) -> &DMatrix<f64> {
        &self.gamma
    }
    /// `||Gamma||_F`.
    pub fn norm(&self) -> f64 {
        self.norm
    }
    /// Forgetting rate of the last update, 1/s.
    pub fn forgetting_rate(&self) -> f64 {
        self.lambda
    }
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// One sample: rows `w` (m x p, only the first `m` rows used), targets `y` (m), period
    /// `h`. Updates `theta` and the gain. Returns `false` (and changes nothing) when the
    /// innovation matrix is not positive definite.
    pub fn update(&mut self, w: &DMatrix<f64>, y: &[f64], h: f64, theta: &mut [f64]) -> bool {
        let m = self.s.nrows();
        self.lambda = match self.cfg.forgetting {
            Forgetting::None => 0.0,
            Forgetting::Exponential { rate } => rate,
            Forgetting::BoundedGain { rate, max_norm } => {
                (rate * (1.0 - self.norm / max_norm)).max(0.0)
            }
        };
        let a = exp_neg(self.lambda * h);
        if m == 1 {
            return self.update_scalar(w, y[0], h, a, theta);
        }
        self.update_rows(w, y, h, a, theta)
    }

    /// The `m`-row case on contiguous columns: `W^T` is copied once, then every product is
    /// an axpy or a dot over a column (the covariance is symmetric: its column `r` is its
    /// row `r`).
    fn update_rows(
        &mut self,
        w: &DMatrix<f64>,
        y: &[f64],
        h: f64,
        a: f64,
        theta: &mut [f64],
    ) -> bool {
        let p = self.gamma.nrows();
        let m = self.s.nrows();
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        // wt = W^T (p x m, column c = row c of W).
        let ws = w.as_slice();
        let wrows = w.nrows();
        for c in 0..m {
            for k in 0..p {
                self.wt[k + c * p] = ws[c + k * wrows];
            }
        }
        // G = Gamma W^T, column by column: sum_k Gamma[:, k] wt[k, c].
        let gamma = self.gamma.as_slice();
        let g = self.g.as_mut_slice();
        g.fill(0.0);
        for c in 0..m {
            let gc = &mut g[c * p..(c + 1) * p];
            for k in 0..p {
                let f = self.wt[k + c * p];
                if f != 0.0 {
                    for (x, gk) in gc.iter_mut().zip(&gamma[k * p..(k + 1) * p]) {
                        *x += gk * f;
                    }
                }
            }
        }
        // S = (a / h) I + W G (lower triangle), innovation z = W theta - y.
        for i in 0..m {
            let wi = &self.wt[i * p..(i + 1) * p];
            for j in 0..=i {
                let d = dot(wi, &g[j * p..(j + 1) * p]);
                self.s[(i, j)] = if i == j { a / h + d } else { d };
            }
            self.z[i] = dot(wi, theta) - y[i];
        }
        self.innovation = (self.z.iter().map(|e| e * e).sum::<f64>() / m as f64).sqrt();
        self.innovation_rows[..m].copy_from_slice(&self.z[..m]);
        if cholesky_in_place(&mut self.s, 1e-300).is_err() {
            self.skipped += 1;
            return false;
        }
        cholesky_solve_in_place(&self.s, &mut self.z);
        // theta -= G S^-1 e.
        for c in 0..m {
            let zc = self.z[c];
            for (t, gc) in theta.iter_mut().zip(&g[c * p..(c + 1) * p]) {
                *t -= gc * zc;
            }
        }
        // H = G L^-T (columns: forward substitution over columns), so G S^-1 G^T = H H^T.
        for i in 0..m {
            for k in 0..i {
                let l = self.s[(i, k)];
                let (head, tail) = g.split_at_mut(i * p);
                for (x, gk) in tail[..p].iter_mut().zip(&head[k * p..(k + 1) * p]) {
                    *x -= l * gk;
                }
            }
            let inv = 1.0 / self.s[(i, i)];
            for x in &mut g[i * p..(i + 1) * p] {
                *x *= inv;
            }
        }
        // Gamma = (Gamma - H H^T) / a on the lower triangle, column by column.
        let inv_a = 1.0 / a;
        let gamma = self.gamma.as_mut_slice();
        let mut sq = 0.0;
        for c in 0..p {
            let col = &mut gamma[c * p..(c + 1) * p];
            for k in 0..m {
                let hk = &g[k * p..(k + 1) * p];
                let hc = hk[c];
                if hc != 0.0 {
                    for r in c..p {
                        col[r] -= hk[r] * hc;
                    }
                }
            }
            for r in c..p {
                let v = col[r] * inv_a;
                col[r] = v;
                sq += if r == c { v * v } else { 2.0 * v * v };
            }
        }
        mirror_lower(&mut self.gamma);
        self.norm = sq.sqrt();
        self.guard_definiteness();
        true
    }

    /// The one-row case (the energy model): `g = Gamma w`, `s = a / h + w . g`,
    /// `theta -= g e / s`, `Gamma = (Gamma - u u^T) / a` with `u = g / sqrt(s)`, on contiguous
    /// slices.
    fn update_scalar(
        &mut self,
        w: &DMatrix<f64>,
        y: f64,
        h: f64,
        a: f64,
        theta: &mut [f64],
    ) -> bool {
        let p = self.gamma.nrows();
        let w = &w.as_slice()[..p]; // 1 x p, column-major: contiguous
        let gamma = self.gamma.as_mut_slice();
        let g = &mut self.g.as_mut_slice()[..p];
        for r in 0..p {
            let col = &gamma[r * p..(r + 1) * p]; // column r = row r (symmetric)
            g[r] = col.iter().zip(w).map(|(x, y)| x * y).sum();
        }
        let s = a / h + w.iter().zip(g.iter()).map(|(x, y)| x * y).sum::<f64>();
        let e = w.iter().zip(theta.iter()).map(|(x, y)| x * y).sum::<f64>() - y;
        self.innovation = e.abs();
        self.innovation_rows[0] = e;
        if !(s.is_finite() && s > 0.0) {
            self.skipped += 1;
            return false;
        }
        let f = e / s;
        for r in 0..p {
            theta[r] -= g[r] * f;
        }
        // From here on g holds u = g / sqrt(s).
        // u = g / sqrt(s): u_r u_c == u_c u_r bit for bit, so Gamma stays exactly symmetric.
        let k = 1.0 / s.sqrt();
        for x in g.iter_mut() {
            *x *= k;
        }
        let inv_a = 1.0 / a;
        let mut sq = 0.0;
        let mut min_diag = f64::INFINITY;
        for c in 0..p {
            let gc = g[c];
            let col = &mut gamma[c * p..(c + 1) * p];
            for r in 0..p {
                let v = (col[r] - g[r] * gc) * inv_a;
                col[r] = v;
                sq += v * v;
            }
            min_diag = min_diag.min(col[c]);
        }
        self.norm = sq.sqrt();
        // A NaN anywhere reaches sq; min ignores NaN, so both are checked.
        if !(min_diag > 0.0 && sq.is_finite()) {
            self.guard_definiteness();
        }
        true
    }
}

/// `exp(-x)` for `x >= 0`: below 1e-2 by its Taylor series to `x^6` (truncation below
/// `x^7 / 5040 < 2e-18`, under the rounding of the result), else `f64::exp`. The forgetting
/// pole `exp(-lambda h)` is evaluated every sample with `lambda h` typically ~1e-3.
#[inline]
fn exp_neg(x: f64) -> f64 {
    if (0.0..1e-2).contains(&x) {
        1.0 - x
            * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0 - x / 720.0)))))
    } else {
        (-x).exp()
    }
}

fn frobenius(a: &DMatrix<f64>) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Without forgetting, the recursion equals the batch least-squares solution with the
    /// prior `(theta0, Gamma0^-1)`.
    #[test]
    fn recursion_equals_batch_solution() {
        let (p, m, samples, h) = (4, 2, 30, 0.01);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let cfg = LsGainConfig {
            initial: 10.0,
            forgetting: Forgetting::None,
        };
        let mut ls = LeastSquares::new(cfg, p, m).unwrap();
        let mut theta = vec![0.0; p];
        let mut normal = DMatrix::identity(p, p) / 10.0;
        let mut rhs = nalgebra::DVector::zeros(p);
        for _ in 0..samples {
            let w = DMatrix::from_fn(m, p, |_, _| rng.random_range(-1.0..1.0));
            let y: Vec<f64> = (0..m).map(|_| rng.random_range(-1.0..1.0)).collect();
            assert!(ls.update(&w, &y, h, &mut theta));
            normal += h * w.transpose() * &w;
            rhs += h * w.transpose() * nalgebra::DVector::from_row_slice(&y);
        }
        let want = normal.clone().cholesky().unwrap().solve(&rhs);
        let gamma_want = normal.try_inverse().unwrap();
        for i in 0..p {
            assert!(
                (theta[i] - want[i]).abs() < 1e-10,
                "{} vs {}",
                theta[i],
                want[i]
            );
            for j in 0..p {
                assert!((ls.gamma()[(i, j)] - gamma_want[(i, j)]).abs() < 1e-10);
            }
        }
    }

    /// Bounded-gain forgetting with no excitation: the gain grows to the bound and stays.
    #[test]
    fn bounded_gain_does_not_wind_up() {
        let p = 3;
        let cfg = LsGainConfig {
            initial: 0.1,
            forgetting: Forgetting::BoundedGain {
                rate: 50.0,
                max_norm: 10.0,
            },
        };
        let mut ls = LeastSquares::new(cfg, p, 1).unwrap();
        ls.check_period(0.001).unwrap();
        let w = DMatrix::zeros(1, p);
        let mut theta = vec![1.0; p];
        let mut peak: f64 = 0.0;
        for _ in 0..200_000 {
            ls.update(&w, &[0.0], 0.001, &mut theta);
            peak = peak.max(ls.norm());
        }
        assert!(peak <= 10.0, "peak {peak}");
        assert!(ls.norm() > 9.9, "grew to {}", ls.norm());
    }
}

#[cfg(test)]
mod exp_tests {
    #[test]
    fn series_matches_exp() {
        for k in 0..2000 {
            let x = k as f64 * 1e-5;
            let (a, b) = (super::exp_neg(x), (-x).exp());
            assert!((a - b).abs() <= 2.0 * f64::EPSILON * b, "{x}: {a} vs {b}");
        }
        assert_eq!(super::exp_neg(0.5), (-0.5f64).exp());
    }
}
