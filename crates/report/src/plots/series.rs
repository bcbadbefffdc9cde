//! What a figure is made of (lines, panels, figures) and how a column becomes a line:
//! split at non-finite samples, decimated, and its value range padded for the axis.

use plotters::style::RGBColor;

/// Series longer than `DECIMATE_BUCKETS * 4` points are reduced to the first, minimum,
/// maximum and last point of each of `DECIMATE_BUCKETS` time buckets (which draws the same).
const DECIMATE_BUCKETS: usize = 2000;

/// Samples per decimation bucket above which a dashed line is drawn solid and lighter
/// instead: the envelope of a long run zigzags inside each bucket, and dashing that path
/// would cost a dash per pixel of its length (a 10-minute run's SVG 8 times a 24-s one's).
pub(super) const DENSE_SAMPLES_PER_BUCKET: usize = 50;

/// One drawn line: a label, its finite runs of `(t, y)` points (a gap at non-finite values).
pub(super) struct Series {
    pub(super) label: String,
    pub(super) runs: Vec<Vec<(f64, f64)>>,
    pub(super) color: RGBColor,
    pub(super) dashed: bool,
    /// More than [`DENSE_SAMPLES_PER_BUCKET`] samples per bucket were decimated.
    pub(super) dense: bool,
}

/// Whether `samples` samples are dense in the sense of [`DENSE_SAMPLES_PER_BUCKET`].
pub(super) fn dense(samples: usize) -> bool {
    samples > DENSE_SAMPLES_PER_BUCKET * DECIMATE_BUCKETS
}

pub(super) struct Panel {
    pub(super) caption: String,
    pub(super) y_desc: String,
    pub(super) series: Vec<Series>,
}

pub(super) struct Figure {
    pub(super) stem: &'static str,
    pub(super) title: String,
    pub(super) panels: Vec<Panel>,
}

/// Splits `(t, y)` at non-finite values and decimates long runs (see [`DECIMATE_BUCKETS`]).
pub(super) fn runs(t: &[f64], y: &[f64], (t0, t1): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for (&ti, &yi) in t.iter().zip(y) {
        if ti.is_finite() && yi.is_finite() {
            run.push((ti, yi));
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    for r in &mut out {
        if r.len() > 4 * DECIMATE_BUCKETS {
            *r = decimate(r, (t0, t1));
        }
    }
    out
}

/// M4 decimation: per time bucket, the first, minimum, maximum and last point, in order.
fn decimate(run: &[(f64, f64)], (t0, t1): (f64, f64)) -> Vec<(f64, f64)> {
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    let bucket =
        |t: f64| (((t - t0) / span * DECIMATE_BUCKETS as f64) as usize).min(DECIMATE_BUCKETS - 1);
    let mut out = Vec::with_capacity(4 * DECIMATE_BUCKETS + 4);
    let mut i = 0;
    while i < run.len() {
        let b = bucket(run[i].0);
        let start = i;
        let (mut lo, mut hi) = (i, i);
        while i < run.len() && bucket(run[i].0) == b {
            if run[i].1 < run[lo].1 {
                lo = i;
            }
            if run[i].1 > run[hi].1 {
                hi = i;
            }
            i += 1;
        }
        let mut idx = [start, lo, hi, i - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(run[k]);
                last = k;
            }
        }
    }
    out
}

pub(super) fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens a degenerate range and pads a proper one by 5 % on each side, without overflowing.
pub(super) fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    const LIMIT: f64 = 1e300;
    let (lo, hi) = (lo.clamp(-LIMIT, LIMIT), hi.clamp(-LIMIT, LIMIT));
    let half_span = 0.5 * hi - 0.5 * lo;
    let pad = if half_span > f64::EPSILON * hi.abs().max(lo.abs()) && half_span > 0.0 {
        0.1 * half_span
    } else if lo == 0.0 {
        1.0
    } else {
        0.1 * lo.abs()
    };
    (lo - pad, hi + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_never_overflows_or_collapses() {
        let (lo, hi) = padded((-f64::MAX, f64::MAX));
        assert!(lo.is_finite() && hi.is_finite() && lo < hi);
        assert_eq!(padded((0.0, 0.0)), (-1.0, 1.0));
        let (lo, hi) = padded((2.0, 2.0));
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded((0.0, 1.0));
        assert!((lo + 0.05).abs() < 1e-12 && (hi - 1.05).abs() < 1e-12);
    }

    #[test]
    fn decimation_keeps_extremes_order_and_gaps() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
        y[50_000] = 5.0; // a spike must survive
        y[70_000] = f64::NAN; // a gap splits the line
        let r = runs(&t, &y, (t[0], t[n - 1]));
        assert_eq!(r.len(), 2);
        let total: usize = r.iter().map(Vec::len).sum();
        assert!(total <= 4 * DECIMATE_BUCKETS + 8, "{total} points");
        assert!(r[0].iter().any(|p| p.1 == 5.0));
        assert!(r.iter().all(|run| run.windows(2).all(|w| w[0].0 < w[1].0)));
        assert_eq!(r[0].first().unwrap().0, 0.0);
        assert_eq!(r[1].last().unwrap().0, t[n - 1]);
        // Short series are kept as they are.
        assert_eq!(runs(&t[..10], &y[..10], (0.0, 1.0))[0].len(), 10);
    }
}
