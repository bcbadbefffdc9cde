//! From a log to the samples a regression sees: a uniform grid, the zero-phase low-pass filter
//! (cutoff from the data's spectrum or given), velocities and accelerations by 5-point central
//! differences of the filtered signals, and the same filter applied to the torques (with the
//! hold kernel when the torque is a zero-order hold, so that torque and acceleration stand for
//! the same stretch of time).

use super::log::{RobotLog, TorqueTiming};
use super::signal::{
    derivative, hold_average, resample, uniform_grid, Grid, ZeroPhaseLowPass, DEFAULT_ORDER,
};
use super::spectrum::cutoff_from_accelerations;
use super::IdentError;

/// The low-pass filter's cutoff.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Cutoff {
    /// From the spectrum of the accelerations ([`cutoff_from_accelerations`]).
    #[default]
    Auto,
    /// Given, Hz.
    Hz(f64),
    /// No filter.
    None,
}

/// How the log is turned into regression samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrepareConfig {
    /// Default [`Cutoff::Auto`].
    pub cutoff: Cutoff,
    /// The Butterworth order (even, 2 to 8). Default [`DEFAULT_ORDER`] (4; 8 forward-backward).
    pub order: usize,
}

impl Default for PrepareConfig {
    fn default() -> Self {
        Self {
            cutoff: Cutoff::Auto,
            order: DEFAULT_ORDER,
        }
    }
}

/// What the filter did, for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterReport {
    /// Hz; `None`: not filtered.
    pub cutoff_hz: Option<f64>,
    /// Hz, each joint's cutoff from the acceleration spectrum (infinite: signal to the band
    /// edge), when the cutoff was chosen from the data.
    pub joint_cutoffs_hz: Option<Vec<f64>>,
    pub order: usize,
    /// The sample interval of the grid, s.
    pub h: f64,
    /// The log was resampled (uneven samples).
    pub resampled: bool,
    /// Samples dropped at each end (differentiation stencil and filter transient).
    pub trimmed: usize,
    /// The torque was treated as a zero-order hold.
    pub hold: bool,
    /// The logged velocity was used (else the positions' derivative).
    pub velocity_from_log: bool,
    /// The logged velocity's delay behind the positions' derivative, s (`None`: no velocity
    /// logged).
    pub velocity_lag_s: Option<f64>,
}

/// Regression samples: `len x n` row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared {
    pub n: usize,
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// Filtered (and hold-matched) torques: the regression's targets.
    pub tau: Vec<f64>,
    /// The raw measured torques at the same samples (the residuals are against these).
    pub tau_raw: Vec<f64>,
    pub filter: FilterReport,
}

impl Prepared {
    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Turns `log` (checked for `n` joints) into regression samples.
pub fn prepare(log: &RobotLog, n: usize, cfg: &PrepareConfig) -> Result<Prepared, IdentError> {
    log.check(n)?;
    let grid: Grid = uniform_grid(&log.t)?;
    let len = grid.len;
    let on_grid = |x: &[f64]| -> Result<Vec<f64>, IdentError> {
        if grid.uneven {
            let mut out = vec![0.0; len];
            resample(&log.t, x, &grid, &mut out)?;
            Ok(out)
        } else {
            Ok(x.to_vec())
        }
    };
    let all = |s: &[Vec<f64>]| -> Result<Vec<Vec<f64>>, IdentError> {
        s.iter().map(|c| on_grid(c)).collect()
    };
    let q = all(&log.q)?;
    let qd_log = match &log.qd {
        Some(s) => Some(all(s)?),
        None => None,
    };
    let tau = all(&log.tau)?;
    let fs = 1.0 / grid.h;
    // The velocity from the positions (unfiltered 5-point differences).
    let mut vq: Vec<Vec<f64>> = Vec::with_capacity(n);
    for c in &q {
        let mut d = vec![0.0; len];
        derivative(c, grid.h, &mut d)?;
        vq.push(d);
    }
    let (cutoff, bandwidth) = match cfg.cutoff {
        Cutoff::None => (None, None),
        Cutoff::Hz(f) => (Some(f), None),
        Cutoff::Auto => {
            let channels: Vec<&[f64]> = q.iter().map(|c| c.as_slice()).collect();
            let (c, joints) = cutoff_from_accelerations(&channels, grid.h)?;
            (c, Some(joints))
        }
    };
    let filter = match cutoff {
        Some(f) => Some(
            ZeroPhaseLowPass::butterworth(cfg.order, f, fs).map_err(|e| match e {
                IdentError::Config {
                    value, expected, ..
                } => IdentError::Config {
                    field: "cutoff".into(),
                    value,
                    expected,
                },
                e => e,
            })?,
        ),
        None => None,
    };
    let filtered = |x: &[f64]| -> Result<Vec<f64>, IdentError> {
        match &filter {
            Some(f) => {
                let mut out = vec![0.0; x.len()];
                f.apply(x, &mut out)?;
                Ok(out)
            }
            None => Ok(x.to_vec()),
        }
    };
    let hold = log.torque_timing == TorqueTiming::ZeroOrderHold;
    // Edges: the 5-point stencils need two samples on each side (twice over when the velocity
    // is differentiated from the positions); the filter's transient dies within a few cutoff
    // periods.
    let transient = cutoff.map_or(0, |f| (2.0 * fs / f).ceil() as usize);
    let trim = 4 + transient;
    if len <= 2 * trim + 16 {
        return Err(IdentError::Length {
            what: "the log".into(),
            got: len,
            expected: format!(
                "more than {} samples (the filter's transient and the stencils drop {trim} at each end)",
                2 * trim + 16
            ),
        });
    }
    let keep = trim..len - trim;
    let vq_f: Vec<Vec<f64>> = vq.iter().map(|c| filtered(c)).collect::<Result<_, _>>()?;
    // The logged velocity, unless it lags the positions' derivative (a causal filter in the
    // drive): the least-squares delay `d` of `qd(t) = v(t - d) = v(t) - d a(t)` over the kept
    // samples; more than a tenth of a sample and the positions' derivative is used.
    let (velocity, lag) = match &qd_log {
        None => (VelocitySource::Positions, None),
        Some(v) => {
            let vl: Vec<Vec<f64>> = v.iter().map(|c| filtered(c)).collect::<Result<_, _>>()?;
            let (mut num, mut den) = (0.0, 0.0);
            let mut a = vec![0.0; len];
            for j in 0..n {
                derivative(&vq_f[j], grid.h, &mut a)?;
                for k in keep.clone() {
                    num += (vq_f[j][k] - vl[j][k]) * a[k];
                    den += a[k] * a[k];
                }
            }
            let d = if den > 0.0 { num / den } else { 0.0 };
            if d.abs() > 0.1 * grid.h {
                (VelocitySource::Positions, Some(d))
            } else {
                (VelocitySource::Logged(vl), Some(d))
            }
        }
    };
    let kept = keep.len();
    let mut out = Prepared {
        n,
        t: keep.clone().map(|k| grid.t0 + k as f64 * grid.h).collect(),
        q: vec![0.0; kept * n],
        qd: vec![0.0; kept * n],
        qdd: vec![0.0; kept * n],
        tau: vec![0.0; kept * n],
        tau_raw: vec![0.0; kept * n],
        filter: FilterReport {
            cutoff_hz: cutoff,
            joint_cutoffs_hz: bandwidth,
            order: cfg.order,
            h: grid.h,
            resampled: grid.uneven,
            trimmed: trim,
            hold,
            velocity_from_log: matches!(velocity, VelocitySource::Logged(_)),
            velocity_lag_s: lag,
        },
    };
    let mut dd = vec![0.0; len];
    let mut th = vec![0.0; len];
    for j in 0..n {
        let qf = filtered(&q[j])?;
        let qdf = match &velocity {
            VelocitySource::Logged(v) => &v[j],
            VelocitySource::Positions => &vq_f[j],
        };
        derivative(qdf, grid.h, &mut dd)?;
        let tf = filtered(&tau[j])?;
        if hold {
            hold_average(&tf, &mut th)?;
        } else {
            th.copy_from_slice(&tf);
        }
        for (r, k) in keep.clone().enumerate() {
            out.q[r * n + j] = qf[k];
            out.qd[r * n + j] = qdf[k];
            out.qdd[r * n + j] = dd[k];
            out.tau[r * n + j] = th[k];
            out.tau_raw[r * n + j] = tau[j][k];
        }
    }
    Ok(out)
}

enum VelocitySource {
    Logged(Vec<Vec<f64>>),
    Positions,
}
