//! The batch least-squares regression: rows `A theta = b` per sample and joint, from the
//! joint-torque regressor of the prepared samples (four states per SIMD lane group), the
//! friction and offset columns, and the a priori rest of the model moved into `b`; folded into
//! a QR factor chunk by chunk (memory bounded by the chunk, not the log).

use std::ops::Range;

use nalgebra::{DMatrix, DVector};

use super::prepare::Prepared;
use super::IdentError;
use crate::dynamics::batch::{regressor_batch, BatchWs};
use crate::estimation::{FrictionColumns, Parameterization, Unknowns};
use crate::model::{Model, PARAMS_PER_BODY};

/// Samples per regressor call and QR fold.
const CHUNK: usize = 512;

/// Which rigid-body columns the rows carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Columns {
    /// The base parameters (independent columns): full column rank.
    Base,
    /// Every unknown column of the full vector (rank deficient; the consistent fit's).
    Full,
}

/// The regression's layout: rigid columns, then viscous and Coulomb friction per joint (if
/// chosen), then a torque offset per joint (if chosen).
#[derive(Clone, Debug)]
pub struct Regression {
    par: Parameterization,
    offsets: bool,
    n: usize,
    ws: BatchWs,
    y: Vec<f64>,
}

impl Regression {
    /// `model` is the a priori model: its known parameters and, for joints whose friction is
    /// not estimated, its friction, go to the right-hand side.
    pub fn new(
        model: &Model,
        unknowns: &Unknowns,
        friction: FrictionColumns,
        offsets: bool,
    ) -> Result<Self, IdentError> {
        if *unknowns == Unknowns::PayloadPointMass {
            return Err(IdentError::Config {
                field: "estimate".into(),
                value: "\"payload-point-mass\"".into(),
                expected: "\"all\", \"last-body\", \"payload\" or body names (a point mass's inertia is not linear in its parameters)".into(),
            });
        }
        let par =
            Parameterization::new(model, unknowns, friction).map_err(|e| IdentError::Config {
                field: "estimate".into(),
                value: format!("{unknowns:?}"),
                expected: e.to_string(),
            })?;
        let n = model.dof();
        Ok(Self {
            par,
            offsets,
            n,
            ws: BatchWs::new(model),
            y: vec![0.0; CHUNK * n * n * PARAMS_PER_BODY],
        })
    }

    pub fn parameterization(&self) -> &Parameterization {
        &self.par
    }
    pub fn offsets(&self) -> bool {
        self.offsets
    }
    /// Number of rigid columns.
    pub fn rigid(&self, cols: Columns) -> usize {
        match cols {
            Columns::Base => self.par.rigid_count(),
            Columns::Full => self.par.columns().len(),
        }
    }
    /// Number of columns: rigid, friction, offsets.
    pub fn width(&self, cols: Columns) -> usize {
        self.rigid(cols) + (self.par.count() - self.par.rigid_count()) + self.offset_count()
    }
    fn offset_count(&self) -> usize {
        if self.offsets {
            self.n
        } else {
            0
        }
    }
    /// First column of the friction coefficients.
    pub fn friction_start(&self, cols: Columns) -> usize {
        self.rigid(cols)
    }
    /// First column of the offsets.
    pub fn offset_start(&self, cols: Columns) -> usize {
        self.width(cols) - self.offset_count()
    }

    /// Column names: the base parameters' (`body.param`) or every unknown column's, then
    /// `joint.viscous`, `joint.coulomb`, `joint.offset`.
    pub fn names(&self, model: &Model, cols: Columns) -> Vec<String> {
        let mut names: Vec<String> = match cols {
            Columns::Base => self.par.names()[..self.par.rigid_count()].to_vec(),
            Columns::Full => self
                .par
                .columns()
                .iter()
                .map(|&c| {
                    let body = match self.par.payload() {
                        Some(_) => "payload",
                        None => model.joints()[c / PARAMS_PER_BODY].body.as_str(),
                    };
                    format!(
                        "{body}.{}",
                        crate::model::PARAMETER_NAMES[c % PARAMS_PER_BODY]
                    )
                })
                .collect(),
        };
        names.extend_from_slice(&self.par.names()[self.par.rigid_count()..]);
        if self.offsets {
            names.extend(model.joints().iter().map(|j| format!("{}.offset", j.name)));
        }
        names
    }

    /// Rows of samples `range` (row `r n + j`: sample `range.start + r`, joint `j`):
    /// `a` gets the columns, `b` the prepared torque less the known part (the a priori
    /// parameters' torque, the armature's, and the friction not estimated). `a` and `b` are
    /// resized to `range.len() n` rows.
    pub fn rows(
        &mut self,
        model: &Model,
        prep: &Prepared,
        range: Range<usize>,
        cols: Columns,
        a: &mut DMatrix<f64>,
        b: &mut DVector<f64>,
    ) -> Result<(), IdentError> {
        let n = self.n;
        let s = range.len();
        let width = self.width(cols);
        if a.shape() != (s * n, width) {
            *a = DMatrix::zeros(s * n, width);
        }
        if b.len() != s * n {
            *b = DVector::zeros(s * n);
        }
        let st = range.start * n..range.end * n;
        let r0 = self.rigid(cols);
        let ycount = s * n * n * PARAMS_PER_BODY;
        if self.y.len() < ycount {
            self.y.resize(ycount, 0.0);
        }
        let y = &mut self.y[..ycount];
        regressor_batch(
            model,
            &mut self.ws,
            &prep.q[st.clone()],
            &prep.qd[st.clone()],
            &prep.qdd[st.clone()],
            y,
        )?;
        let known = self.par.known();
        let fr = self.par.friction();
        let rigid: &[usize] = match cols {
            Columns::Base => self.par.independent(),
            Columns::Full => self.par.columns(),
        };
        let arm = model.armature();
        for k in 0..s {
            let yk = &y[k * n * n * PARAMS_PER_BODY..(k + 1) * n * n * PARAMS_PER_BODY];
            let g = range.start + k;
            let qd = &prep.qd[g * n..(g + 1) * n];
            let qdd = &prep.qdd[g * n..(g + 1) * n];
            for i in 0..n {
                let row = k * n + i;
                let yrow = |c: usize| yk[i + c * n];
                let mut kn = arm[i] * qdd[i];
                for (c, &p) in known.iter().enumerate() {
                    if p != 0.0 {
                        kn += yrow(c) * p;
                    }
                }
                for (col, &c) in rigid.iter().enumerate() {
                    a[(row, col)] = yrow(c);
                }
                let j = model.joints()[i].friction;
                let mut col = r0;
                let sign = crate::model::friction_sign(qd[i]);
                if fr.viscous {
                    for jj in 0..n {
                        a[(row, col + jj)] = if jj == i { qd[i] } else { 0.0 };
                    }
                    col += n;
                } else {
                    kn += j.viscous * qd[i];
                }
                if fr.coulomb {
                    for jj in 0..n {
                        a[(row, col + jj)] = if jj == i { sign } else { 0.0 };
                    }
                    col += n;
                } else {
                    kn += j.coulomb * sign;
                }
                if self.offsets {
                    for jj in 0..n {
                        a[(row, col + jj)] = if jj == i { 1.0 } else { 0.0 };
                    }
                }
                b[row] = prep.tau[g * n + i] - kn;
            }
        }
        Ok(())
    }

    /// Calls `f(first sample, A, b)` on the rows of `range`, [`CHUNK`] samples at a time
    /// (memory bounded by the chunk, not the log).
    fn for_each_chunk(
        &mut self,
        model: &Model,
        prep: &Prepared,
        range: Range<usize>,
        cols: Columns,
        mut f: impl FnMut(usize, &mut DMatrix<f64>, &mut DVector<f64>),
    ) -> Result<(), IdentError> {
        let (mut a, mut b) = (DMatrix::zeros(0, 0), DVector::zeros(0));
        let mut s = range.start;
        while s < range.end {
            let e = (s + CHUNK).min(range.end);
            self.rows(model, prep, s..e, cols, &mut a, &mut b)?;
            f(s, &mut a, &mut b);
            s = e;
        }
        Ok(())
    }

    /// Folds the rows of `range`, joint `j`'s scaled by `weights[j]`, into `acc`.
    pub fn fold(
        &mut self,
        model: &Model,
        prep: &Prepared,
        range: Range<usize>,
        cols: Columns,
        weights: &[f64],
        acc: &mut QrAccumulator,
    ) -> Result<(), IdentError> {
        let n = self.n;
        self.for_each_chunk(model, prep, range, cols, |_, a, b| {
            for r in 0..a.nrows() {
                let w = weights[r % n];
                a.row_mut(r).scale_mut(w);
                b[r] *= w;
            }
            acc.push(a, b);
        })
    }

    /// Per-joint root mean square of `tau - (known + A x)` over `range`, `tau` the raw
    /// measured torques (`raw`) or the prepared ones (what is fitted), and the predictions
    /// (`range.len() x n` row-major).
    pub fn residual_rms(
        &mut self,
        model: &Model,
        prep: &Prepared,
        range: Range<usize>,
        cols: Columns,
        x: &[f64],
        raw: bool,
    ) -> Result<(Vec<f64>, Vec<f64>), IdentError> {
        let n = self.n;
        let mut sq = vec![0.0; n];
        let mut pred = Vec::with_capacity(range.len() * n);
        let x = DVector::from_column_slice(x);
        let m = range.len().max(1) as f64;
        self.for_each_chunk(model, prep, range, cols, |s, a, b| {
            let ax = &*a * &x;
            for r in 0..a.nrows() {
                let g = s * n + r;
                // b = tau_prepared - known, so known = tau_prepared - b.
                let p = prep.tau[g] - b[r] + ax[r];
                pred.push(p);
                let d = if raw { prep.tau_raw[g] } else { prep.tau[g] } - p;
                sq[r % n] += d * d;
            }
        })?;
        Ok((sq.iter().map(|v| (v / m).sqrt()).collect(), pred))
    }

    /// `(||w (b - A x)||, ||w A x||)` over `range`, row `r n + j` weighted by `weights[j]`:
    /// the residual and the explained part of the weighted problem at `x`.
    pub fn weighted_norms(
        &mut self,
        model: &Model,
        prep: &Prepared,
        range: Range<usize>,
        cols: Columns,
        x: &[f64],
        weights: &[f64],
    ) -> Result<(f64, f64), IdentError> {
        let n = self.n;
        let x = DVector::from_column_slice(x);
        let (mut res, mut fit) = (0.0, 0.0);
        self.for_each_chunk(model, prep, range, cols, |_, a, b| {
            let ax = &*a * &x;
            for r in 0..a.nrows() {
                let w = weights[r % n];
                res += (w * (b[r] - ax[r])).powi(2);
                fit += (w * ax[r]).powi(2);
            }
        })?;
        Ok((res.sqrt(), fit.sqrt()))
    }

    /// The long-run covariance of the weighted least-squares score `A_w^T r_w` by batch
    /// means: `S = sum_b G_b G_b^T`, `G_b` the score summed over block `b` of `block`
    /// consecutive samples (`r = b - A x`, rows weighted by `weights`). With
    /// `C = (A_w^T A_w)^-1`, `C S C` is the estimate's covariance whatever the residual's
    /// correlation over less than a block (the sandwich; White, Newey-West).
    #[allow(clippy::too_many_arguments)]
    pub fn score_covariance(
        &mut self,
        model: &Model,
        prep: &Prepared,
        range: Range<usize>,
        cols: Columns,
        x: &[f64],
        weights: &[f64],
        block: usize,
    ) -> Result<DMatrix<f64>, IdentError> {
        let p = x.len();
        let n = self.n;
        let block = block.max(1);
        let xv = DVector::from_column_slice(x);
        let mut s_mat = DMatrix::zeros(p, p);
        let mut g = DVector::zeros(p);
        let mut in_block = 0;
        self.for_each_chunk(model, prep, range, cols, |_, a, b| {
            let ax = &*a * &xv;
            for k in 0..a.nrows() / n {
                for j in 0..n {
                    let r = k * n + j;
                    let res = weights[j] * weights[j] * (b[r] - ax[r]);
                    for c in 0..p {
                        g[c] += a[(r, c)] * res;
                    }
                }
                in_block += 1;
                if in_block == block {
                    s_mat.ger(1.0, &g, &g, 1.0);
                    g.fill(0.0);
                    in_block = 0;
                }
            }
        })?;
        if in_block > 0 {
            s_mat.ger(1.0, &g, &g, 1.0);
        }
        Ok(s_mat)
    }
}

/// A least-squares problem folded row block by row block into `R` and `Q^T b` (Householder QR
/// of `[R; A_block]`): numerically the QR of the whole stack, in `p x p` memory.
#[derive(Clone, Debug)]
pub struct QrAccumulator {
    pub r: DMatrix<f64>,
    pub qtb: DVector<f64>,
    /// The residual sum of squares of the rows folded so far at the least-squares solution.
    pub rss: f64,
    pub rows: usize,
}

impl QrAccumulator {
    pub fn new(p: usize) -> Self {
        Self {
            r: DMatrix::zeros(p, p),
            qtb: DVector::zeros(p),
            rss: 0.0,
            rows: 0,
        }
    }
    pub fn push(&mut self, a: &DMatrix<f64>, b: &DVector<f64>) {
        let p = self.r.ncols();
        let c = a.nrows();
        let mut stack = DMatrix::zeros(p + c, p);
        stack.view_mut((0, 0), (p, p)).copy_from(&self.r);
        stack.view_mut((p, 0), (c, p)).copy_from(a);
        let mut rhs = DVector::zeros(p + c);
        rhs.rows_mut(0, p).copy_from(&self.qtb);
        rhs.rows_mut(p, c).copy_from(b);
        let qr = stack.qr();
        qr.q_tr_mul(&mut rhs);
        self.r = qr.r();
        self.qtb = rhs.rows(0, p).into_owned();
        self.rss += rhs.rows(p, c).norm_squared();
        self.rows += c;
    }
}
