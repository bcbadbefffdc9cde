//! One sample of the least-squares update in covariance form (Woodbury): the `m`-row case
//! (the torque model) and the one-row case (the energy model).

use nalgebra::DMatrix;

use super::forgetting::exp_neg;
use super::LeastSquares;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place, mirror_lower};

impl LeastSquares {
    /// One sample: rows `w` (m x p, only the first `m` rows used), targets `y` (m), period
    /// `h`. Updates `theta` and the gain. Returns `false`, leaving `theta` and the gain as they
    /// were, when the innovation matrix is not positive definite or the gate refuses the
    /// sample ([`LeastSquares::verdict`]); the innovation and the gate's state are those of
    /// this sample either way.
    pub fn update(&mut self, w: &DMatrix<f64>, y: &[f64], h: f64, theta: &mut [f64]) -> bool {
        let m = self.s.nrows();
        self.lambda = self.cfg.forgetting.rate(self.norm);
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
        // The estimate's share of S against the noise's (the gate's `confident`).
        let share = (0..m).map(|i| self.s[(i, i)]).sum::<f64>() - m as f64 * a / h;
        if cholesky_in_place(&mut self.s, 1e-300).is_err() {
            self.skipped += 1;
            self.verdict = super::Verdict::Accept;
            return false;
        }
        cholesky_solve_in_place(&self.s, &mut self.z);
        if self.gate.is_some() {
            let d2 = dot(&self.innovation_rows[..m], &self.z[..m]);
            let confident = share <= m as f64 * a / h;
            let v = Self::judge(
                &mut self.gate,
                &mut self.verdict,
                d2,
                confident,
                h,
                self.row_scale,
            );
            if v != super::Verdict::Accept {
                return false;
            }
        }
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
            self.verdict = super::Verdict::Accept;
            return false;
        }
        if self.gate.is_some() {
            let confident = s - a / h <= a / h;
            let v = Self::judge(
                &mut self.gate,
                &mut self.verdict,
                e * e / s,
                confident,
                h,
                self.row_scale,
            );
            if v != super::Verdict::Accept {
                return false;
            }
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
