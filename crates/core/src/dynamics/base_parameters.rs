//! Base (identifiable) inertial parameters, found numerically.
//!
//! Stack joint-torque regressors at random states into `W` (Gautier 1990), take the QR
//! decomposition with column pivoting `W P = Q R`, keep the `r` columns whose `|R_kk|` exceed
//! `tol |R_00|` as independent (`W_1`), and express the rest as `W_2 = W_1 beta` with
//! `beta = R_11^-1 R_12`. The base parameters are `pi_b = pi_1 + beta pi_2`, and
//! `Y pi = Y_1 pi_b` for every state. Columns that never act (all zero) are dependent with a
//! zero row of `beta`.

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::batch::{regressor_batch, BatchWs};
use super::DynError;
use crate::model::{JointKind, Model};

/// The identifiable combinations of a chosen set of parameter columns.
#[derive(Clone, Debug)]
pub struct BaseParameters {
    /// Full-vector indices considered (the caller's unknowns), in order.
    pub columns: Vec<usize>,
    /// Full-vector indices of the independent columns (one per base parameter).
    pub independent: Vec<usize>,
    /// Full-vector indices of the dependent columns.
    pub dependent: Vec<usize>,
    /// `r x (p - r)`: `Y[:, dependent] = Y[:, independent] beta`.
    pub beta: DMatrix<f64>,
}

/// Relative threshold on `|R_kk| / |R_00|` below which a column counts as dependent.
pub const DEFAULT_TOLERANCE: f64 = 1e-8;

/// A random state inside the joint limits (angles in `[-pi, pi]` where unlimited, slides in
/// `[-0.5, 0.5]` m), velocities and accelerations uniform in `[-3, 3]`.
pub fn random_state(
    model: &Model,
    rng: &mut ChaCha8Rng,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) {
    for (i, j) in model.joints().iter().enumerate() {
        let (dlo, dhi) = if j.kind == JointKind::Prismatic {
            (-0.5, 0.5)
        } else {
            (-std::f64::consts::PI, std::f64::consts::PI)
        };
        let lo = j
            .limits
            .lower
            .unwrap_or(dlo)
            .max(dlo.min(j.limits.upper.unwrap_or(dlo)));
        let hi = j.limits.upper.unwrap_or(dhi).min(dhi.max(lo));
        q[i] = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        qd[i] = rng.random_range(-3.0..3.0);
        qdd[i] = rng.random_range(-3.0..3.0);
    }
}

/// `count` seeded random states `(q, qd, qdd)` drawn with [`random_state`].
pub fn random_states(
    model: &Model,
    count: usize,
    seed: u64,
) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let n = model.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            random_state(model, &mut rng, &mut q, &mut qd, &mut qdd);
            (q, qd, qdd)
        })
        .collect()
}

impl BaseParameters {
    /// Base parameters of the columns `columns` of the full vector (all when `None`), from
    /// `samples` random states drawn with `seed`.
    pub fn compute(
        model: &Model,
        columns: Option<&[usize]>,
        samples: usize,
        seed: u64,
        tol: f64,
    ) -> Result<Self, DynError> {
        let n = model.dof();
        let p_full = model.n_parameters();
        let columns: Vec<usize> = columns
            .map(|c| c.to_vec())
            .unwrap_or_else(|| (0..p_full).collect());
        if let Some(&bad) = columns.iter().find(|&&c| c >= p_full) {
            return Err(DynError::Dimension {
                what: "parameter column",
                got: bad.to_string(),
                expected: format!("< {p_full}"),
            });
        }
        let p = columns.len();
        let samples = samples.max(p.div_ceil(n.max(1)) + 4);
        // The states drawn one after the other, their regressors in one batched call.
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut q, mut qd, mut qdd) = (
            vec![0.0; samples * n],
            vec![0.0; samples * n],
            vec![0.0; samples * n],
        );
        for s in 0..samples {
            let k = s * n..(s + 1) * n;
            random_state(
                model,
                &mut rng,
                &mut q[k.clone()],
                &mut qd[k.clone()],
                &mut qdd[k],
            );
        }
        let mut y = vec![0.0; samples * n * p_full];
        regressor_batch(model, &mut BatchWs::new(model), &q, &qd, &qdd, &mut y)?;
        let mut w = DMatrix::zeros(samples * n, p);
        for s in 0..samples {
            let ys = &y[s * n * p_full..(s + 1) * n * p_full];
            for (k, &c) in columns.iter().enumerate() {
                for r in 0..n {
                    w[(s * n + r, k)] = ys[r + c * n];
                }
            }
        }
        Ok(Self::from_stacked(&w, &columns, tol))
    }

    /// Base parameters from an already stacked regressor `w` whose columns are `columns`.
    pub fn from_stacked(w: &DMatrix<f64>, columns: &[usize], tol: f64) -> Self {
        let p = w.ncols();
        let qr = w.clone().col_piv_qr();
        let r = qr.r();
        let mut order = DMatrix::from_fn(1, p, |_, c| c as f64);
        qr.p().permute_columns(&mut order);
        let order: Vec<usize> = order.iter().map(|x| *x as usize).collect();
        let r00 = r[(0, 0)].abs();
        let diag = r.nrows().min(p);
        let rank = (0..diag)
            .take_while(|&k| r00 > 0.0 && r[(k, k)].abs() > tol * r00)
            .count();
        let r11 = r.view((0, 0), (rank, rank)).into_owned();
        let r12 = r.view((0, rank), (rank, p - rank)).into_owned();
        let beta = r11
            .solve_upper_triangular(&r12)
            .unwrap_or_else(|| DMatrix::zeros(rank, p - rank));
        let mut ind: Vec<(usize, usize)> = (0..rank).map(|k| (columns[order[k]], k)).collect();
        let mut dep: Vec<(usize, usize)> =
            (rank..p).map(|k| (columns[order[k]], k - rank)).collect();
        // Present both sets in full-vector order; permute beta to match.
        ind.sort();
        dep.sort();
        let beta = DMatrix::from_fn(rank, p - rank, |i, j| beta[(ind[i].1, dep[j].1)]);
        Self {
            columns: columns.to_vec(),
            independent: ind.iter().map(|x| x.0).collect(),
            dependent: dep.iter().map(|x| x.0).collect(),
            beta,
        }
    }

    /// Number of base parameters.
    pub fn count(&self) -> usize {
        self.independent.len()
    }

    /// `pi_b = pi[independent] + beta pi[dependent]` from a full parameter vector.
    pub fn to_base(&self, pi_full: &[f64], out: &mut [f64]) {
        for (i, &c) in self.independent.iter().enumerate() {
            let mut s = pi_full[c];
            for (j, &d) in self.dependent.iter().enumerate() {
                s += self.beta[(i, j)] * pi_full[d];
            }
            out[i] = s;
        }
    }

    /// A full-vector representative of `pi_base`: independent entries set to it, dependent
    /// ones to zero; columns outside [`BaseParameters::columns`] are left as they are.
    pub fn to_full(&self, pi_base: &[f64], out: &mut [f64]) {
        for (i, &c) in self.independent.iter().enumerate() {
            out[c] = pi_base[i];
        }
        for &d in &self.dependent {
            out[d] = 0.0;
        }
    }

    /// The base regressor: the independent columns of a full regressor.
    pub fn base_regressor(&self, y_full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        for (k, &c) in self.independent.iter().enumerate() {
            out.set_column(k, &y_full.column(c));
        }
    }
}
