//! A sweep's cases: the grid or the samples, each a plain serialisable record (the base
//! scenario and its `--set` overrides) that any engine can run, and the share of a shard.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::spec::{AxisValues, Sampling, SweepSpec};
use crate::LoadError;

/// One case of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Position in the sweep, from 0.
    pub index: usize,
    /// The index zero-padded to the sweep's width (`"007"`): file names sort in case order.
    pub id: String,
    /// The base scenario (built-in, thesis experiment or path).
    pub scenario: String,
    /// The sweep's fixed overrides, then one `key=value` per axis (TOML values).
    pub sets: Vec<String>,
    /// Each axis's key and value, in the sweep's axis order.
    pub axes: Vec<(String, toml::Value)>,
}

/// Largest grid accepted (a typo such as `to = 1000000` fails here, not after hours).
pub const MAX_CASES: usize = 10_000_000;

/// How many values a grid axis takes, and the k-th one.
fn grid_len(v: &AxisValues) -> usize {
    match v {
        AxisValues::List(l) => l.len(),
        AxisValues::Integers { from, to, step } => ((to - from) / step) as usize + 1,
        AxisValues::Reals { from, to, step } => {
            let s = step.expect("a grid's real range has a step (checked)");
            ((to - from) / s + 1e-9).floor() as usize + 1
        }
    }
}

/// A real rounded to 12 decimals, so that `0.1 + 2 * 0.1` reads `0.3`.
fn tidy(x: f64) -> f64 {
    format!("{x:.12}").parse().unwrap_or(x)
}

fn grid_value(v: &AxisValues, k: usize) -> toml::Value {
    match v {
        AxisValues::List(l) => l[k].clone(),
        AxisValues::Integers { from, step, .. } => toml::Value::Integer(from + step * k as i64),
        AxisValues::Reals { from, step, .. } => {
            toml::Value::Float(tidy(from + k as f64 * step.expect("checked")))
        }
    }
}

/// The value at `u` in [0, 1) of the axis (a uniform draw maps to a uniform value; a real
/// range with a step takes the nearest of its steps).
fn sampled_value(v: &AxisValues, u: f64) -> toml::Value {
    let pick = |n: usize| ((u * n as f64) as usize).min(n - 1);
    match v {
        AxisValues::List(l) => l[pick(l.len())].clone(),
        AxisValues::Integers { from, to, step } => {
            let n = ((to - from) / step) as usize + 1;
            toml::Value::Integer(from + step * pick(n) as i64)
        }
        AxisValues::Reals { from, to, step } => {
            let x = from + u * (to - from);
            // With a step, the nearest value of the grid from + k step (within the range).
            toml::Value::Float(match step {
                Some(s) => tidy((from + ((x - from) / s).round() * s).min(*to)),
                None => x,
            })
        }
    }
}

/// `key=value` for `--set`.
pub fn set_string(key: &str, value: &toml::Value) -> String {
    format!("{key}={value}")
}

/// Every case of the sweep, in order.
pub fn cases(spec: &SweepSpec) -> Result<Vec<Case>, LoadError> {
    let values: Vec<Vec<toml::Value>> = match spec.sampling {
        Sampling::Grid => {
            let lens: Vec<usize> = spec.axes.iter().map(|a| grid_len(&a.values)).collect();
            let total = lens
                .iter()
                .try_fold(1usize, |acc, &n| acc.checked_mul(n))
                .filter(|&n| n <= MAX_CASES)
                .ok_or_else(|| LoadError::Field {
                    field: "axis".into(),
                    value: format!("sizes {lens:?}"),
                    expected: format!("a grid of at most {MAX_CASES} cases"),
                })?;
            (0..total)
                .map(|mut i| {
                    // Mixed radix, the last axis fastest.
                    let mut ks = vec![0; lens.len()];
                    for (a, &n) in lens.iter().enumerate().rev() {
                        ks[a] = i % n;
                        i /= n;
                    }
                    spec.axes
                        .iter()
                        .zip(&ks)
                        .map(|(a, &k)| grid_value(&a.values, k))
                        .collect()
                })
                .collect()
        }
        Sampling::Random | Sampling::LatinHypercube => {
            let n = spec.count.expect("a sampled sweep has a count (checked)");
            if n > MAX_CASES {
                return Err(LoadError::Field {
                    field: "count".into(),
                    value: n.to_string(),
                    expected: format!("at most {MAX_CASES} cases"),
                });
            }
            let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
            // u[a][i]: the draw in [0, 1) of axis a for case i.
            let u: Vec<Vec<f64>> = spec
                .axes
                .iter()
                .map(|_| {
                    if spec.sampling == Sampling::Random {
                        (0..n).map(|_| rng.random_range(0.0..1.0)).collect()
                    } else {
                        let mut strata: Vec<usize> = (0..n).collect();
                        for i in (1..n).rev() {
                            strata.swap(i, rng.random_range(0..=i));
                        }
                        strata
                            .iter()
                            .map(|&s| (s as f64 + rng.random_range(0.0..1.0)) / n as f64)
                            .collect()
                    }
                })
                .collect();
            (0..n)
                .map(|i| {
                    spec.axes
                        .iter()
                        .zip(&u)
                        .map(|(a, ua)| sampled_value(&a.values, ua[i]))
                        .collect()
                })
                .collect()
        }
    };
    let width = values.len().saturating_sub(1).to_string().len();
    Ok(values
        .into_iter()
        .enumerate()
        .map(|(index, vals)| {
            let axes: Vec<(String, toml::Value)> =
                spec.axes.iter().map(|a| a.key.clone()).zip(vals).collect();
            let mut sets = spec.set.clone();
            sets.extend(axes.iter().map(|(k, v)| set_string(k, v)));
            Case {
                index,
                id: format!("{index:0width$}"),
                scenario: spec.scenario.clone(),
                sets,
                axes,
            }
        })
        .collect())
}

/// `I/N` (I from 1 to N): the shard's share is every case whose index is I - 1 modulo N, so
/// shards of any size interleave the grid and take about the same time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    pub fn parse(s: &str) -> Result<Shard, LoadError> {
        let bad = || LoadError::Field {
            field: "--shard".into(),
            value: format!("'{s}'"),
            expected: "I/N with 1 <= I <= N, e.g. 3/8".into(),
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard { index: i, count: n })
    }

    pub fn contains(&self, case: &Case) -> bool {
        case.index % self.count == self.index - 1
    }
}
