//! The summary per group of axis values: how many cases, how many ran to the horizon and
//! completed the cycle, and percentiles of the detection delay, the return time, the
//! identification time and the tip RMS.

use serde::Serialize;
use serde_json::Value;

use super::record::Row;

/// Percentiles of a figure over a group (linear interpolation between order statistics,
/// Hyndman and Fan's type 7, as numpy's default); `never` counts the cases or changes where
/// the figure did not occur (a change never detected, never returned from).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    pub n: usize,
    pub never: usize,
    pub min: Option<f64>,
    pub p05: Option<f64>,
    pub p50: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
}

/// The q-quantile (0 <= q <= 1) of sorted `x`.
pub fn quantile(x: &[f64], q: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let h = q * (x.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(x[lo] + (h - lo as f64) * (x[hi] - x[lo]))
}

impl Spread {
    pub fn of(values: &[Option<f64>]) -> Spread {
        let mut x: Vec<f64> = values.iter().flatten().copied().collect();
        x.sort_by(f64::total_cmp);
        Spread {
            n: x.len(),
            never: values.len() - x.len(),
            min: x.first().copied(),
            p05: quantile(&x, 0.05),
            p50: quantile(&x, 0.5),
            p95: quantile(&x, 0.95),
            max: x.last().copied(),
        }
    }
}

/// One group's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSummary {
    /// The group's axis values (key, value).
    pub group: Vec<(String, Value)>,
    pub cases: usize,
    /// Cases that ran to the horizon.
    pub horizon: usize,
    /// Cases that did not load or panicked.
    pub errors: usize,
    /// Supervised cases whose cycle completed, and their share of the supervised cases and
    /// those that did not load or panicked (when any case was supervised).
    pub cycle_complete: usize,
    pub cycle_rate: Option<f64>,
    /// The incomplete cycles by their first failure (`cycle.failure`), most frequent first.
    pub failures: Vec<(String, usize)>,
    /// Every payload change's detection delay, s (never: not detected).
    pub detection_delay_s: Spread,
    /// Every change's time back to the adaptive mode, s (never: stayed in PD).
    pub return_time_s: Spread,
    /// Every mass parameter's identification time, s.
    pub identification_time_s: Spread,
    /// The tip RMS error of each run, mm.
    pub tip_rms_mm: Spread,
}

/// The values of an indexed family of columns: `PREFIX.K.SUFFIX` for K = 0, 1, ... while
/// `PREFIX.K.PROBE` exists, where `keep(row, K)` holds.
fn family(
    row: &Row,
    prefix: &str,
    probe: &str,
    suffix: &str,
    keep: impl Fn(usize) -> bool,
) -> Vec<Option<f64>> {
    (0..)
        .take_while(|k| row.contains_key(&format!("{prefix}.{k}.{probe}")))
        .filter(|&k| keep(k))
        .map(|k| {
            row.get(&format!("{prefix}.{k}.{suffix}"))
                .and_then(Value::as_f64)
        })
        .collect()
}

fn status(row: &Row) -> &str {
    row.get("status").and_then(Value::as_str).unwrap_or("")
}

/// Figures of `rows` (one group).
fn summarize_group(group: Vec<(String, Value)>, rows: &[&Row]) -> GroupSummary {
    let (mut det, mut ret, mut ident, mut rms) = (vec![], vec![], vec![], vec![]);
    let mut supervised = 0;
    let mut complete = 0;
    let mut failures: Vec<(String, usize)> = vec![];
    for r in rows {
        det.extend(family(
            r,
            "switching.changes",
            "t",
            "detection_delay_s",
            |_| true,
        ));
        ret.extend(family(
            r,
            "switching.changes",
            "t",
            "back_to_adaptive_after_s",
            |_| true,
        ));
        ident.extend(family(
            r,
            "identification",
            "param",
            "identification_time_s",
            |k| {
                r.get(&format!("identification.{k}.unit"))
                    .and_then(Value::as_str)
                    == Some("kg")
            },
        ));
        if matches!(status(r), "ok" | "diverged" | "failed") {
            rms.push(r.get("tip_error_mm.rms").and_then(Value::as_f64));
        }
        if let Some(c) = r.get("cycle.complete").and_then(Value::as_bool) {
            supervised += 1;
            complete += c as usize;
        }
        let why = match status(r) {
            "error" | "panicked" => Some(status(r)),
            _ => r.get("cycle.failure").and_then(Value::as_str),
        };
        if let Some(why) = why {
            match failures.iter_mut().find(|f| f.0 == why) {
                Some(f) => f.1 += 1,
                None => failures.push((why.to_string(), 1)),
            }
        }
    }
    failures.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    GroupSummary {
        group,
        failures,
        cases: rows.len(),
        horizon: rows.iter().filter(|r| status(r) == "ok").count(),
        errors: rows
            .iter()
            .filter(|r| matches!(status(r), "error" | "panicked"))
            .count(),
        cycle_complete: complete,
        // A case that did not load or panicked completed no cycle.
        cycle_rate: (supervised > 0).then(|| {
            let failed = rows
                .iter()
                .filter(|r| matches!(status(r), "error" | "panicked"))
                .count();
            complete as f64 / (supervised + failed) as f64
        }),
        detection_delay_s: Spread::of(&det),
        return_time_s: Spread::of(&ret),
        identification_time_s: Spread::of(&ident),
        tip_rms_mm: Spread::of(&rms),
    }
}

/// A group's axis values, (key, value) in `group_by` order.
type GroupKey = Vec<(String, Value)>;

/// The groups of `rows` by the values of `group_by` (in order of first appearance, rows in
/// case order), each summarised.
pub fn summarize_groups(rows: &[Row], group_by: &[String]) -> Vec<GroupSummary> {
    let mut groups: Vec<(GroupKey, Vec<&Row>)> = vec![];
    for r in rows {
        let key: GroupKey = group_by
            .iter()
            .map(|k| (k.clone(), r.get(k).cloned().unwrap_or(Value::Null)))
            .collect();
        match groups.iter_mut().find(|(g, _)| *g == key) {
            Some((_, members)) => members.push(r),
            None => groups.push((key, vec![r])),
        }
    }
    groups
        .into_iter()
        .map(|(g, members)| summarize_group(g, &members))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&x, 0.5), Some(2.5));
        assert_eq!(quantile(&x, 0.0), Some(1.0));
        assert_eq!(quantile(&x, 1.0), Some(4.0));
        // numpy.percentile([1, 2, 3, 4], 95) = 3.85
        assert!((quantile(&x, 0.95).unwrap() - 3.85).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn spread_counts_what_never_happened() {
        let s = Spread::of(&[Some(0.02), None, Some(0.01)]);
        assert_eq!((s.n, s.never), (2, 1));
        assert_eq!((s.min, s.max), (Some(0.01), Some(0.02)));
    }
}
