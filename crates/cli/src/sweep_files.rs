//! The files of a sweep's folder: `sweep.json` (which sweep, how many cases, the case list's
//! fingerprint), `cases/<id>.json` (a case and its row), the time-series folders, and the
//! printed group table.

use std::path::{Path, PathBuf};

use sacm_io::sweep::{Case, GroupSummary, Row, Spread, SuccessSpec, SweepSpec};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::CliError;

/// `sweep.json`: what identifies a sweep's folder and what a merge needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepHeader {
    pub name: String,
    pub scenario: String,
    pub axes: Vec<String>,
    pub group_by: Vec<String>,
    pub success: SuccessSpec,
    pub case_count: usize,
    /// FNV-1a (64 bit) of every case's JSON, in order: two folders hold the same sweep when
    /// their fingerprints agree.
    pub fingerprint: String,
}

impl SweepHeader {
    pub fn new(spec: &SweepSpec, cases: &[Case]) -> Self {
        Self {
            name: spec.name.clone(),
            scenario: spec.scenario.clone(),
            axes: spec.axes.iter().map(|a| a.key.clone()).collect(),
            group_by: spec.group_by.clone(),
            success: spec.success,
            case_count: cases.len(),
            fingerprint: fingerprint(cases),
        }
    }
}

pub fn fingerprint(cases: &[Case]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in cases {
        for b in serde_json::to_vec(c).expect("a case serialises") {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::Load(sacm_io::LoadError::Io {
            path: path.display().to_string(),
            source: e,
        })
    })?;
    serde_json::from_str(&text).map_err(|e| {
        CliError::Load(sacm_io::LoadError::Json {
            path: path.display().to_string(),
            source: e,
        })
    })
}

/// Writes `text` to a temporary file beside `path` and renames it: a killed sweep leaves
/// whole result files or none.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), CliError> {
    let tmp = path.with_extension("tmp");
    let err = |source| CliError::Write {
        path: path.display().to_string(),
        source,
    };
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// Every `(case index, row)` under `dir/cases`, by index.
pub fn read_rows(dir: &Path) -> Result<Vec<(usize, Row)>, CliError> {
    let cases = dir.join("cases");
    let entries = std::fs::read_dir(&cases).map_err(|e| {
        CliError::Load(sacm_io::LoadError::Io {
            path: cases.display().to_string(),
            source: e,
        })
    })?;
    let mut rows = vec![];
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().and_then(|x| x.to_str()) != Some("json") {
            continue;
        }
        let v: Value = read_json(&p)?;
        let bad = || CliError::Arg {
            field: p.display().to_string(),
            value: "a file without case.index or row".into(),
            expected: "a case result written by sacm sweep".into(),
        };
        let k = v["case"]["index"].as_u64().ok_or_else(bad)? as usize;
        rows.push((k, v["row"].as_object().cloned().ok_or_else(bad)?));
    }
    rows.sort_by_key(|r| r.0);
    Ok(rows)
}

/// A hive partition's value: characters other than letters, digits, `.`, `-` and `_`
/// become `_`.
fn partition_value(v: &toml::Value) -> String {
    let s = match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `dir/series/KEY=VALUE/.../case=ID`: readable as one dataset with hive partitioning
/// (pyarrow, polars, DuckDB).
pub fn series_dir(dir: &Path, c: &Case) -> PathBuf {
    let mut d = dir.join("series");
    for (k, v) in &c.axes {
        d.push(format!("{k}={}", partition_value(v)));
    }
    d.push(format!("case={}", c.id));
    d
}

fn ms(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{:.0}", 1e3 * x))
}

fn s2(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.2}"))
}

fn spread(s: &Spread, f: fn(Option<f64>) -> String) -> String {
    let never = if s.never > 0 {
        format!(" ({} never)", s.never)
    } else {
        String::new()
    };
    format!("{} / {} / {}{never}", f(s.p50), f(s.p95), f(s.max))
}

/// The groups as a table on stdout.
pub fn print_groups(groups: &[GroupSummary]) {
    println!(
        "group | cases | horizon | cycle complete | detection ms p50/p95/max | return s p50/p95/max | identification s p50/p95/max | tip RMS mm p50/p95/max"
    );
    for g in groups {
        let name = if g.group.is_empty() {
            "all".to_string()
        } else {
            g.group
                .iter()
                .map(|(k, v)| format!("{k}={}", v.as_str().map_or(v.to_string(), String::from)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "{name} | {} | {} | {} | {} | {} | {} | {}",
            g.cases,
            g.horizon,
            g.cycle_rate.map_or("-".into(), |r| format!(
                "{} ({:.1} %)",
                g.cycle_complete,
                100.0 * r
            )),
            spread(&g.detection_delay_s, ms),
            spread(&g.return_time_s, s2),
            spread(&g.identification_time_s, s2),
            spread(&g.tip_rms_mm, s2),
        );
    }
}
