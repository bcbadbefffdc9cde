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
pub(super) fn runs(t: &[f64], y: &[f64], t_range: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut b = RunsBuilder::new(t_range);
    for (&ti, &yi) in t.iter().zip(y) {
        b.push(ti, yi);
    }
    b.finish()
}

/// One decimation bucket's first, lowest, highest and latest point, with their indices in
/// the run.
#[derive(Clone, Copy, Debug)]
struct Bucket {
    index: usize,
    first: (usize, (f64, f64)),
    lo: (usize, (f64, f64)),
    hi: (usize, (f64, f64)),
    last: (usize, (f64, f64)),
}

/// [`runs`] as the samples arrive: a run is kept whole up to `4 DECIMATE_BUCKETS` points and
/// reduced to its buckets' first, minimum, maximum and last point (M4) beyond, so that what
/// it holds does not grow with the run. `t_range` sets the buckets.
pub(crate) struct RunsBuilder {
    t_range: (f64, f64),
    done: Vec<Vec<(f64, f64)>>,
    /// The current run's points while it is short.
    raw: Vec<(f64, f64)>,
    /// The current run's decimated points and its open bucket.
    m4: Vec<(f64, f64)>,
    bucket: Option<Bucket>,
    len: usize,
}

impl RunsBuilder {
    pub(crate) fn new(t_range: (f64, f64)) -> Self {
        Self {
            t_range,
            done: Vec::new(),
            raw: Vec::new(),
            m4: Vec::new(),
            bucket: None,
            len: 0,
        }
    }

    fn bucket_of(&self, t: f64) -> usize {
        let (t0, t1) = self.t_range;
        let span = (t1 - t0).max(f64::MIN_POSITIVE);
        (((t - t0) / span * DECIMATE_BUCKETS as f64) as usize).min(DECIMATE_BUCKETS - 1)
    }

    fn close_bucket(&mut self) {
        if let Some(b) = self.bucket.take() {
            let mut idx = [b.first, b.lo, b.hi, b.last];
            idx.sort_unstable_by_key(|p| p.0);
            let mut last = usize::MAX;
            for (k, p) in idx {
                if k != last {
                    self.m4.push(p);
                    last = k;
                }
            }
        }
    }

    fn end_run(&mut self) {
        self.close_bucket();
        if self.len > 4 * DECIMATE_BUCKETS {
            self.done.push(std::mem::take(&mut self.m4));
        } else if self.len > 0 {
            self.done.push(std::mem::take(&mut self.raw));
        }
        self.raw.clear();
        self.m4.clear();
        self.len = 0;
    }

    /// One sample (a non-finite one ends the current run).
    pub(crate) fn push(&mut self, t: f64, y: f64) {
        if !(t.is_finite() && y.is_finite()) {
            self.end_run();
            return;
        }
        let (i, p, b) = (self.len, (t, y), self.bucket_of(t));
        self.len += 1;
        if self.len <= 4 * DECIMATE_BUCKETS {
            self.raw.push(p);
        } else if !self.raw.is_empty() {
            self.raw = Vec::new();
        }
        match &mut self.bucket {
            Some(c) if c.index == b => {
                if y < c.lo.1 .1 {
                    c.lo = (i, p);
                }
                if y > c.hi.1 .1 {
                    c.hi = (i, p);
                }
                c.last = (i, p);
            }
            _ => {
                self.close_bucket();
                self.bucket = Some(Bucket {
                    index: b,
                    first: (i, p),
                    lo: (i, p),
                    hi: (i, p),
                    last: (i, p),
                });
            }
        }
    }

    /// The runs, decimated where long.
    pub(crate) fn finish(mut self) -> Vec<Vec<(f64, f64)>> {
        self.end_run();
        self.done
    }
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
