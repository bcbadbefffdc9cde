//! Signal processing for `sacm identify`: put an unevenly sampled log onto a uniform grid
//! ([`uniform_grid`], [`resample`]), filter without phase lag ([`ZeroPhaseLowPass`]; the cutoff
//! from the data: [`super::spectrum`]), differentiate
//! ([`derivative`]) and average held torques as the derivative sees them ([`hold_average`]).
//! Times in s, frequencies in Hz, rates in samples/s; results go into caller buffers; bad
//! input gives an [`IdentError`] naming the argument, never a panic.

use super::IdentError;
use std::f64::consts::PI;

/// Butterworth order used when the caller has no reason to choose another.
pub const DEFAULT_ORDER: usize = 4;

/// A uniform time grid `t0 + k h`, `k = 0..len`, built from a log's time stamps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// First grid time, s (the first time stamp).
    pub t0: f64,
    /// Grid step, s (the median sample interval).
    pub h: f64,
    /// Number of grid points; the last one is not after the last time stamp (to 1e-9 h).
    pub len: usize,
    /// Some sample interval differs from `h` by more than `1e-6 h`.
    pub uneven: bool,
}

impl Grid {
    /// The time of grid point `k`, s.
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.h
    }
}

fn config(field: impl Into<String>, value: impl ToString, exp: impl Into<String>) -> IdentError {
    let (field, value, expected) = (field.into(), value.to_string(), exp.into());
    IdentError::Config {
        field,
        value,
        expected,
    }
}

fn length(what: &str, got: usize, expected: impl Into<String>) -> IdentError {
    IdentError::Length {
        what: what.into(),
        got,
        expected: expected.into(),
    }
}

fn check_finite(what: &str, x: &[f64]) -> Result<(), IdentError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(IdentError::Numerical {
            what: format!("{what}[{k}] = {}", x[k]),
            why: "not finite".into(),
        }),
        None => Ok(()),
    }
}

fn check_positive(field: &str, v: f64, unit: &str) -> Result<(), IdentError> {
    if v.is_finite() && v > 0.0 {
        return Ok(());
    }
    Err(config(field, v, format!("finite and > 0 {unit}")))
}

/// The median of a sorted, non-empty slice.
fn median_sorted(v: &[f64]) -> f64 {
    0.5 * (v[(v.len() - 1) / 2] + v[v.len() / 2])
}

/// Checks that `t` (s) is finite and strictly increasing with at least `min_len` samples.
fn check_times(t: &[f64], min_len: usize) -> Result<(), IdentError> {
    if t.len() < min_len {
        return Err(length("t", t.len(), format!("at least {min_len} samples")));
    }
    for k in 0..t.len() {
        if !t[k].is_finite() {
            return Err(config(format!("t[{k}]"), t[k], "a finite time in s"));
        }
        if k > 0 && t[k] <= t[k - 1] {
            let after = format!("> t[{}] = {}", k - 1, t[k - 1]);
            return Err(config(format!("t[{k}]"), t[k], after));
        }
    }
    Ok(())
}

/// The uniform grid for time stamps `t` (s): from `t[0]` with step `h` = the median interval
/// (robust to dropped or late samples), as many points as fit up to the last stamp. Errors if
/// `t` has < 16 samples, is not finite or not strictly increasing (naming the index and both
/// values), or if the grid would have >= 2 points per sample (mostly interpolated gaps).
pub fn uniform_grid(t: &[f64]) -> Result<Grid, IdentError> {
    check_times(t, 16)?;
    let n = t.len();
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_by(f64::total_cmp);
    let h = median_sorted(&dt);
    let uneven = dt.iter().any(|d| (d - h).abs() > 1e-6 * h);
    let steps = ((t[n - 1] - t[0]) / h + 1e-9).floor();
    if steps >= 2.0 * n as f64 {
        let span = format!("{} s = {steps} h, h = {h} s", t[n - 1] - t[0]);
        return Err(config("t", span, format!("< {} h for {n} samples", 2 * n)));
    }
    Ok(Grid {
        t0: t[0],
        h,
        len: steps as usize + 1,
        uneven,
    })
}

/// Resamples `x(t)` onto `grid`, writing `out[k] = x(grid.time(k))`.
///
/// Local cubic (four-point Lagrange) interpolation: on `[t_j, t_{j+1}]` the cubic through
/// `t_{j-1} .. t_{j+2}` (the first or last four samples at the ends). The error
/// `x''''(xi)/24 prod (t - t_i)` is at most `x''''/24 H^4` (`1.5 x''''/24 H^4` in the end
/// intervals), `H` the largest local interval: O(h^4) also on uneven grids, where Catmull-Rom
/// slopes would give O(h^3). A grid time within `1e-9 h` of a stamp copies that sample, so an
/// even log is copied exactly. Errors: `t` as in [`uniform_grid`] (but >= 4 samples); `x`
/// not finite or not as long; `out` not `grid.len` long; the grid beyond `t` by > `1e-6 h`.
pub fn resample(t: &[f64], x: &[f64], grid: &Grid, out: &mut [f64]) -> Result<(), IdentError> {
    check_times(t, 4)?;
    let n = t.len();
    if x.len() != n {
        return Err(length("x", x.len(), format!("{n} (the length of t)")));
    }
    check_finite("x", x)?;
    if out.len() != grid.len {
        return Err(length("out", out.len(), format!("{} (grid.len)", grid.len)));
    }
    check_positive("grid.h", grid.h, "s")?;
    let (tol, first, last) = (1e-6 * grid.h, grid.t0, grid.time(grid.len.max(1) - 1));
    if !(first.is_finite() && first >= t[0] - tol && last <= t[n - 1] + tol) {
        let within = format!("within [{}, {}] s (t)", t[0], t[n - 1]);
        return Err(config("grid", format!("[{first}, {last}] s"), within));
    }
    let snap = 1e-9 * grid.h;
    let mut j = 0;
    for (k, o) in out.iter_mut().enumerate() {
        let g = grid.time(k);
        while j + 2 < n && t[j + 1] <= g {
            j += 1;
        }
        *o = if (g - t[j]).abs() <= snap {
            x[j]
        } else if (g - t[j + 1]).abs() <= snap {
            x[j + 1]
        } else {
            let i0 = j.saturating_sub(1).min(n - 4);
            let mut v = 0.0;
            for m in i0..i0 + 4 {
                let others = (i0..i0 + 4).filter(|&i| i != m);
                v += x[m] * others.map(|i| (g - t[i]) / (t[m] - t[i])).product::<f64>();
            }
            v
        };
    }
    Ok(())
}

/// A zero-phase Butterworth low-pass: the digital Butterworth filter (bilinear transform with
/// the cutoff pre-warped, `K = tan(pi fc / fs)`) as cascaded second-order sections, applied
/// forwards and backwards. Its magnitude response is `|H|^2 = 1/(1 + (tan(pi f/fs)/K)^(2N))`
/// with zero phase.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroPhaseLowPass {
    order: usize,
    cutoff_hz: f64,
    sample_rate_hz: f64,
    sos: Vec<[f64; 6]>,
}

impl ZeroPhaseLowPass {
    /// Designs the order-`order` (2, 4, 6 or 8) Butterworth low-pass with cutoff `cutoff_hz`
    /// (Hz, in `(0, sample_rate_hz / 2)`) at `sample_rate_hz` (samples/s).
    ///
    /// Analog prototype poles pair into sections `w^2 / (s^2 + 2 zeta w s + w^2)`,
    /// `zeta = sin((2k+1) pi / (2N))`; with `s = 2 fs (1 - z^-1)/(1 + z^-1)` and `w = 2 fs K`
    /// each is `K^2 (1 + z^-1)^2 / (a0 + 2(K^2 - 1) z^-1 + (1 - 2 zeta K + K^2) z^-2)`,
    /// `a0 = 1 + 2 zeta K + K^2`: unit DC gain per section, ordered like scipy's `zpk2sos`
    /// (poles nearest the unit circle last).
    pub fn butterworth(
        order: usize,
        cutoff_hz: f64,
        sample_rate_hz: f64,
    ) -> Result<Self, IdentError> {
        if !matches!(order, 2 | 4 | 6 | 8) {
            return Err(config("order", order, "2, 4, 6 or 8"));
        }
        check_positive("sample_rate_hz", sample_rate_hz, "samples/s")?;
        if !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * sample_rate_hz) {
            let nyquist = format!("in (0, {}) Hz", 0.5 * sample_rate_hz);
            return Err(config("cutoff_hz", cutoff_hz, nyquist));
        }
        let k = (PI * cutoff_hz / sample_rate_hz).tan();
        let k2 = k * k;
        let sos = (0..order / 2)
            .rev()
            .map(|i| {
                let zeta = ((2 * i + 1) as f64 * PI / (2 * order) as f64).sin();
                let a0 = 1.0 + 2.0 * zeta * k + k2;
                let (a1, a2) = (2.0 * (k2 - 1.0) / a0, (1.0 - 2.0 * zeta * k + k2) / a0);
                // b0 = K^2/a0 = (1 + a1 + a2)/4 in exact arithmetic; this form keeps the DC
                // gain of the rounded coefficients at 1 ((1 + a1) + a2 is exact, Sterbenz).
                let b0 = (1.0 + a1 + a2) / 4.0;
                [b0, 2.0 * b0, b0, 1.0, a1, a2]
            })
            .collect();
        Ok(Self {
            order,
            cutoff_hz,
            sample_rate_hz,
            sos,
        })
    }

    /// Filter order N (of one pass).
    pub fn order(&self) -> usize {
        self.order
    }

    /// Cutoff, Hz: where one pass has `|H|^2 = 1/2` and the zero-phase filter gain 1/2.
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// Sample rate, samples/s.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The sections in scipy's `sos` layout `[b0, b1, b2, 1, a1, a2]`.
    pub fn sos(&self) -> &[[f64; 6]] {
        &self.sos
    }

    /// Padding on each side: `3 (2 sections + 1)`, as scipy's `sosfiltfilt`.
    pub fn pad_len(&self) -> usize {
        3 * (self.sos.len() + 1 + self.sos.len())
    }

    /// The zero-phase magnitude response `|H(f)|^2` at `f_hz` (Hz), evaluated from the
    /// sections: the factor by which `apply` scales a sinusoid of frequency `f_hz` (1 at DC,
    /// 1/2 at the cutoff). Periodic in the sample rate.
    pub fn gain(&self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz / self.sample_rate_hz;
        let (s1, c1) = w.sin_cos();
        let (s2, c2) = (2.0 * w).sin_cos();
        let sq =
            |[p0, p1, p2]: [f64; 3]| (p0 + p1 * c1 + p2 * c2).powi(2) + (p1 * s1 + p2 * s2).powi(2);
        let section = |s: &[f64; 6]| sq([s[0], s[1], s[2]]) / sq([1.0, s[4], s[5]]);
        self.sos.iter().map(section).product()
    }

    /// Filters `x` forwards and backwards into `out` (same length), like scipy's
    /// `sosfiltfilt(sos, x, padtype="odd")`: `x` is extended at each end by the odd
    /// reflection `2 x[0] - x[i]` (and `2 x[n-1] - x[n-1-i]`), `i = 1..=p`,
    /// `p = min(pad_len(), n - 1)`, and each pass starts every section in steady state.
    ///
    /// One difference: scipy's steady state (`sosfilt_zi`) assumes the input was constant
    /// before the start, which leaves a transient on a slope when the filter's memory exceeds
    /// the padding (a ramp misses by 5% of its rise over 1000 samples at `fc = fs/200`). Here
    /// each pass assumes the least-squares line `c + s n` through its first `p + 1` samples: a
    /// section starts in `c z_step + s z_ramp` and passes the line `(G c + s c_r) + G s n` on
    /// (`G` its DC gain, `G n + c_r` its response to `n`). For a constant this is scipy's
    /// state; constants and ramps pass to rounding. Errors: `x` empty or not finite; `out` not
    /// as long.
    pub fn apply(&self, x: &[f64], out: &mut [f64]) -> Result<(), IdentError> {
        let n = x.len();
        if n == 0 {
            return Err(length("x", 0, "at least 1 sample"));
        }
        if out.len() != n {
            return Err(length("out", out.len(), format!("{n} (the length of x)")));
        }
        check_finite("x", x)?;
        let p = self.pad_len().min(n - 1);
        let mut ext = Vec::with_capacity(n + 2 * p);
        ext.extend((1..=p).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=p).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        self.pass(&mut ext, p);
        ext.reverse();
        self.pass(&mut ext, p);
        ext.reverse();
        out.copy_from_slice(&ext[p..p + n]);
        Ok(())
    }

    /// One causal pass in place, each section started in the steady state of the line fitted
    /// to the first `p + 1` samples.
    fn pass(&self, buf: &mut [f64], p: usize) {
        let (mut c, mut s) = line_fit(&buf[..=p]);
        for &[b0, b1, b2, _, a1, a2] in &self.sos {
            // (1 + a1) + a2 is exact for low cutoffs (Sterbenz), where it cancels.
            let a_sum = 1.0 + a1 + a2;
            let g = (b0 + b1 + b2) / a_sum;
            let c_r = (g * (a1 + 2.0 * a2) - (b1 + 2.0 * b2)) / a_sum;
            let (y1, y2) = (c_r - g, c_r - 2.0 * g); // outputs at n = -1, -2 for input n
            let z_step = [b1 - a1 * g + b2 - a2 * g, b2 - a2 * g];
            let z_ramp = [-b1 - a1 * y1 - 2.0 * b2 - a2 * y2, -b2 - a2 * y1];
            let (mut z0, mut z1) = (c * z_step[0] + s * z_ramp[0], c * z_step[1] + s * z_ramp[1]);
            for v in buf.iter_mut() {
                let xv = *v;
                let y = b0 * xv + z0; // transposed direct form II
                z0 = b1 * xv - a1 * y + z1;
                z1 = b2 * xv - a2 * y;
                *v = y;
            }
            (c, s) = (g * c + s * c_r, g * s);
        }
    }
}

/// Least-squares line `c + s k` through `y[k]`, returned as (value at `k = 0`, slope).
fn line_fit(y: &[f64]) -> (f64, f64) {
    let m = y.len() as f64;
    if y.len() < 2 {
        return (y.first().copied().unwrap_or(0.0), 0.0);
    }
    let kbar = 0.5 * (m - 1.0);
    let ybar = y.iter().sum::<f64>() / m;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in y.iter().enumerate() {
        let dk = k as f64 - kbar;
        sxy += dk * (v - ybar);
        sxx += dk * dk;
    }
    let s = sxy / sxx;
    (ybar - s * kbar, s)
}

fn check_pair(x: &[f64], out: &[f64], what: &str) -> Result<(), IdentError> {
    if x.len() < 3 {
        return Err(length(what, x.len(), "at least 3 samples"));
    }
    if out.len() != x.len() {
        return Err(length("out", out.len(), format!("{} (as {what})", x.len())));
    }
    Ok(())
}

/// The derivative of `x` sampled with step `h` (s), in units of x per s: the 5-point central
/// difference `(x[k-2] - 8 x[k-1] + 8 x[k+1] - x[k+2]) / (12 h)` (error `-h^4 x^(5) / 30`,
/// exact for polynomials of degree <= 4) for `2 <= k < n - 2`, the 3-point central
/// `(x[k+1] - x[k-1]) / (2 h)` at `k = 1` and `n - 2`, and the one-sided second-order
/// `(-3 x[0] + 4 x[1] - x[2]) / (2 h)`, `(3 x[n-1] - 4 x[n-2] + x[n-3]) / (2 h)` at the ends.
/// Errors: `h` not finite and > 0; `x` shorter than 3; `out` of another length.
pub fn derivative(x: &[f64], h: f64, out: &mut [f64]) -> Result<(), IdentError> {
    check_positive("h", h, "s")?;
    check_pair(x, out, "x")?;
    let n = x.len();
    out[0] = (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * h);
    out[n - 1] = (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * h);
    for k in [1, n - 2] {
        out[k] = (x[k + 1] - x[k - 1]) / (2.0 * h);
    }
    for k in 2..n.saturating_sub(2) {
        out[k] = (x[k - 2] - 8.0 * x[k - 1] + 8.0 * x[k + 1] - x[k + 2]) / (12.0 * h);
    }
    Ok(())
}

/// The torque that [`derivative`] of the sampled velocity sees when the torque is a
/// zero-order hold (`tau[j]` acts on `[t_j, t_{j+1})`), in units of tau.
///
/// Derivation: with `qdd = tau(t)` piecewise constant, `qd_j = qd_0 + h sum_{i<j} tau_i`, so a
/// stencil `sum_m w_m qd_{k+m} / h` with `sum_m w_m = 0` equals `sum_i tau_i K_{i-k}`, the
/// integral of `qdd` against the piecewise-constant kernel `K_j = sum_{m > j} w_m`. The 5-point
/// weights `(1, -8, 0, 8, -1)/12` at `m = -2..2` give `K_{-2} = K_1 = -1/12`,
/// `K_{-1} = K_0 = 7/12` (sum 1): `out[k] = (-tau[k-2] + 7 tau[k-1] + 7 tau[k] - tau[k+1])/12`.
/// The 3-point `(-1, 0, 1)/2` gives `(tau[k-1] + tau[k])/2` at `k = 1, n-2`; the one-sided
/// `(-3, 4, -1)/2` at `m = 0..2` gives `(3 tau[0] - tau[1])/2` at `k = 0`, `(1, -4, 3)/2` at
/// `m = -2..0` gives `(3 tau[n-2] - tau[n-3])/2` at `k = n-1` (`tau[n-1]` acts after the last
/// sample). So `derivative(qd) == hold_average(tau)` for such a system, to rounding.
/// Errors: `tau` shorter than 3; `out` not as long.
pub fn hold_average(tau: &[f64], out: &mut [f64]) -> Result<(), IdentError> {
    check_pair(tau, out, "tau")?;
    let n = tau.len();
    out[0] = (3.0 * tau[0] - tau[1]) / 2.0;
    out[n - 1] = (3.0 * tau[n - 2] - tau[n - 3]) / 2.0;
    for k in [1, n - 2] {
        out[k] = (tau[k - 1] + tau[k]) / 2.0;
    }
    for k in 2..n.saturating_sub(2) {
        out[k] = (-tau[k - 2] + 7.0 * tau[k - 1] + 7.0 * tau[k] - tau[k + 1]) / 12.0;
    }
    Ok(())
}

#[cfg(test)]
#[path = "signal_tests.rs"]
mod tests;
