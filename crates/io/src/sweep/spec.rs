//! The sweep file: a base scenario, fixed overrides and axes, and how the axes combine.

use std::path::Path;

use serde::Deserialize;

use crate::LoadError;

/// How the axes combine into cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// Every combination of every axis's values (the first axis varies slowest). Default.
    #[default]
    Grid,
    /// `count` cases, each axis drawn independently and uniformly (values: one of them;
    /// integer range: one integer; float range: a real number in it).
    Random,
    /// `count` cases, each axis split into `count` equal strata, one draw per stratum, the
    /// strata paired across axes by independent random permutations (McKay, Beckman and
    /// Conover 1979).
    LatinHypercube,
}

/// One axis as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    key: String,
    values: Option<Vec<toml::Value>>,
    range: Option<RangeFile>,
}

/// `range = { from = 1, to = 100 }`: inclusive ends; `step` (default 1 for integers) spaces
/// a grid's values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeFile {
    from: toml::Value,
    to: toml::Value,
    step: Option<toml::Value>,
}

/// What makes a case a complete cycle (the `cycle.complete` column).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuccessSpec {
    /// Longest accepted detection delay of a payload change, s. Default 0.05.
    pub max_detection_delay_s: f64,
}

impl Default for SuccessSpec {
    fn default() -> Self {
        Self {
            max_detection_delay_s: 0.05,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: Option<String>,
    scenario: String,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    sampling: Sampling,
    count: Option<usize>,
    seed: Option<u64>,
    #[serde(default)]
    axis: Vec<AxisFile>,
    group_by: Option<Vec<String>>,
    #[serde(default)]
    series: bool,
    #[serde(default)]
    success: SuccessSpec,
}

/// An axis's values.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// Listed values (any TOML value: numbers, strings, inline tables).
    List(Vec<toml::Value>),
    /// Integers from `from` to `to` inclusive, every `step`-th.
    Integers { from: i64, to: i64, step: i64 },
    /// Reals from `from` to `to`; a grid takes `from + k step` up to `to` (within 1e-9 step).
    Reals {
        from: f64,
        to: f64,
        step: Option<f64>,
    },
}

/// One axis: a scenario key (the `--set` path) and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: AxisValues,
}

/// A checked sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// Default: the file's stem.
    pub name: String,
    /// The base scenario: a built-in name, a thesis experiment, or a `.toml` path (relative
    /// paths are taken from the sweep file's folder).
    pub scenario: String,
    /// The base scenario as the sweep file writes it (what identifies the sweep, wherever
    /// it is run from).
    pub scenario_as_written: String,
    /// The text of a scenario file (none for a built-in): part of the sweep's identity.
    pub scenario_text: Option<String>,
    /// `--set` overrides applied to every case before its axis values.
    pub set: Vec<String>,
    pub sampling: Sampling,
    /// Number of cases of a sampled sweep.
    pub count: Option<usize>,
    /// The sampler's seed (sampled sweeps). Default 1.
    pub seed: u64,
    pub axes: Vec<Axis>,
    /// Axes whose values define a summary group. Default: every axis but `seed`.
    pub group_by: Vec<String>,
    /// Write each case's time series (hive-partitioned by the axes). Default false.
    pub series: bool,
    pub success: SuccessSpec,
}

fn field(field: impl Into<String>, value: impl ToString, expected: impl Into<String>) -> LoadError {
    LoadError::Field {
        field: field.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    }
}

impl AxisFile {
    fn check(self, k: usize, sampling: Sampling) -> Result<Axis, LoadError> {
        let at = |f: &str| format!("axis[{k}].{f}");
        if self.key.trim().is_empty() || self.key.split('.').any(|p| p.trim().is_empty()) {
            return Err(field(
                at("key"),
                format!("'{}'", self.key),
                "a scenario key path such as seed or sensors.kind",
            ));
        }
        let values = match (self.values, self.range) {
            (Some(v), None) => {
                if v.is_empty() {
                    return Err(field(at("values"), "[]", "at least one value"));
                }
                AxisValues::List(v)
            }
            (None, Some(r)) => match (&r.from, &r.to, &r.step) {
                (toml::Value::Integer(a), toml::Value::Integer(b), s) => {
                    let step = match s {
                        None => 1,
                        Some(toml::Value::Integer(s)) if *s > 0 => *s,
                        Some(s) => return Err(field(at("range.step"), s, "an integer > 0")),
                    };
                    if b < a {
                        return Err(field(
                            at("range.to"),
                            b,
                            format!("an integer >= range.from ({a})"),
                        ));
                    }
                    AxisValues::Integers {
                        from: *a,
                        to: *b,
                        step,
                    }
                }
                (a, b, s) => {
                    let (Some(a), Some(b)) = (number(a), number(b)) else {
                        return Err(field(
                            at("range"),
                            format!("{{ from = {}, to = {} }}", r.from, r.to),
                            "numeric ends",
                        ));
                    };
                    if !(a.is_finite() && b.is_finite() && b >= a) {
                        return Err(field(
                            at("range.to"),
                            b,
                            format!("a finite number >= range.from ({a})"),
                        ));
                    }
                    let step = match s {
                        None => None,
                        Some(s) => match number(s) {
                            Some(x) if x.is_finite() && x > 0.0 => Some(x),
                            _ => return Err(field(at("range.step"), s, "a number > 0")),
                        },
                    };
                    if sampling == Sampling::Grid && step.is_none() {
                        return Err(field(
                            at("range.step"),
                            "absent",
                            "a step: a grid over a real range needs one (or give integer ends)",
                        ));
                    }
                    AxisValues::Reals {
                        from: a,
                        to: b,
                        step,
                    }
                }
            },
            (Some(_), Some(_)) => {
                return Err(field(
                    at("values"),
                    "both values and range",
                    "one of values or range",
                ))
            }
            (None, None) => {
                return Err(field(
                    at("values"),
                    "absent",
                    "values = [...] or range = { from = A, to = B }",
                ))
            }
        };
        Ok(Axis {
            key: self.key.trim().to_string(),
            values,
        })
    }
}

/// Parses and checks a sweep's text; `origin` names it in errors, `dir` anchors a relative
/// scenario path, `stem` is the default name.
pub fn parse_sweep(
    text: &str,
    origin: &str,
    dir: &Path,
    stem: &str,
) -> Result<SweepSpec, LoadError> {
    let de = toml::Deserializer::parse(text).map_err(|e| LoadError::Toml {
        path: origin.into(),
        message: e.to_string(),
    })?;
    let f: SweepFile = serde_path_to_error::deserialize(de).map_err(|e| LoadError::Toml {
        path: origin.into(),
        message: format!("{}: {}", e.path(), e.inner()),
    })?;
    let sampling = f.sampling;
    let axes = f
        .axis
        .into_iter()
        .enumerate()
        .map(|(k, a)| a.check(k, sampling))
        .collect::<Result<Vec<_>, _>>()?;
    for (k, a) in axes.iter().enumerate() {
        if axes[..k].iter().any(|b| b.key == a.key) {
            return Err(field(
                format!("axis[{k}].key"),
                &a.key,
                "a key no other axis names",
            ));
        }
    }
    let count = match (sampling, f.count) {
        (Sampling::Grid, Some(c)) => {
            return Err(field(
                "count",
                c,
                "no count for a grid (its size is the product of the axes' sizes)",
            ))
        }
        (Sampling::Grid, None) => None,
        (_, Some(c)) if c > 0 => Some(c),
        (_, c) => {
            return Err(field(
                "count",
                c.map_or("absent".into(), |c| c.to_string()),
                "a number of cases > 0 for a sampled sweep",
            ))
        }
    };
    if sampling != Sampling::Grid && axes.is_empty() {
        return Err(field("axis", "[]", "at least one axis to sample"));
    }
    let group_by = match f.group_by {
        Some(g) => {
            for (k, key) in g.iter().enumerate() {
                if !axes.iter().any(|a| &a.key == key) {
                    return Err(field(
                        format!("group_by[{k}]"),
                        format!("'{key}'"),
                        format!(
                            "one of the axes' keys ({})",
                            axes.iter()
                                .map(|a| a.key.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            }
            g
        }
        None => axes
            .iter()
            .filter(|a| a.key != "seed")
            .map(|a| a.key.clone())
            .collect(),
    };
    let d = f.success.max_detection_delay_s;
    if !(d.is_finite() && d > 0.0) {
        return Err(field(
            "success.max_detection_delay_s",
            d,
            "a finite number of seconds > 0",
        ));
    }
    let scenario_as_written = f.scenario.clone();
    let scenario = if f.scenario.to_ascii_lowercase().ends_with(".toml")
        && Path::new(&f.scenario).is_relative()
    {
        dir.join(&f.scenario).display().to_string()
    } else {
        f.scenario
    };
    let scenario_text = scenario
        .to_ascii_lowercase()
        .ends_with(".toml")
        .then(|| std::fs::read_to_string(&scenario).ok())
        .flatten();
    Ok(SweepSpec {
        name: f.name.unwrap_or_else(|| stem.to_string()),
        scenario,
        scenario_as_written,
        scenario_text,
        set: f.set,
        sampling,
        count,
        seed: f.seed.unwrap_or(1),
        axes,
        group_by,
        series: f.series,
        success: f.success,
    })
}

/// Reads and checks a sweep file.
pub fn load_sweep(path: &str) -> Result<SweepSpec, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| LoadError::Io {
        path: path.into(),
        source: e,
    })?;
    let p = Path::new(path);
    let dir = p.parent().unwrap_or(Path::new("."));
    let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
    parse_sweep(&text, path, dir, stem)
}
