//! The files of a sweep's folder: `sweep.json` (which sweep, how many cases, the case list's
//! fingerprint), `cases/<id>.json` (a case and its row), the time-series folders, and the
//! printed group table.

use std::path::{Path, PathBuf};

use sacm_io::sweep::{quantile, Case, GroupSummary, Row, Spread, SuccessSpec, SweepSpec};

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
    /// Whether each case's time series is written.
    pub series: bool,
    /// FNV-1a (64 bit) of what makes the results: the base scenario as written and its
    /// file's text, every case's overrides in order, the success rule, `series` and the
    /// sacm version. Two folders hold the same sweep when their fingerprints agree.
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
            series: spec.series,
            fingerprint: fingerprint(spec, cases),
        }
    }
}

fn fingerprint(spec: &SweepSpec, cases: &[Case]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes.iter().chain([0xffu8].iter()) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(env!("CARGO_PKG_VERSION").as_bytes());
    eat(spec.scenario_as_written.as_bytes());
    eat(spec.scenario_text.as_deref().unwrap_or("").as_bytes());
    eat(&serde_json::to_vec(&spec.success).expect("json"));
    eat(&[spec.series as u8]);
    for c in cases {
        eat(c.index.to_string().as_bytes());
        for s in &c.sets {
            eat(s.as_bytes());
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
    write_via_temporary(path, |tmp| {
        std::fs::write(tmp, text).map_err(|source| CliError::Write {
            path: path.display().to_string(),
            source,
        })
    })
}

/// `write` into a temporary file beside `path`, then the rename.
pub fn write_via_temporary(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), CliError>,
) -> Result<(), CliError> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    let tmp = path.with_file_name(name);
    write(&tmp)?;
    std::fs::rename(&tmp, path).map_err(|source| CliError::Write {
        path: path.display().to_string(),
        source,
    })
}

/// Every `(case index, row)` under `dir/cases`, by index; a file of another sweep (another
/// fingerprint) or an index outside the sweep is an error.
pub fn read_rows(dir: &Path, header: &SweepHeader) -> Result<Vec<(usize, Row)>, CliError> {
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
        if v["fingerprint"] != header.fingerprint.as_str() || k >= header.case_count {
            return Err(CliError::Arg {
                field: p.display().to_string(),
                value: format!(
                    "a result of another sweep (fingerprint {})",
                    v["fingerprint"]
                ),
                expected: format!(
                    "a case of sweep '{}' ({} cases, fingerprint {})",
                    header.name, header.case_count, header.fingerprint
                ),
            });
        }
        rows.push((k, v["row"].as_object().cloned().ok_or_else(bad)?));
    }
    rows.sort_by_key(|r| r.0);
    Ok(rows)
}

/// A hive partition's value: a string as itself, anything else as its TOML text, through
/// [`file_part`].
fn partition_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => file_part(s),
        other => file_part(&other.to_string()),
    }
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
    outln!(
        "group | cases | horizon | cycle complete | detection ms p50/p95/max | return s p50/p95/max | identification s p50/p95/max | tip RMS mm p50/p95/max | failures"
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
        outln!(
            "{name} | {} | {} | {} | {} | {} | {} | {} | {}",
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
            g.failures
                .iter()
                .map(|(w, n)| format!("{w} {n}"))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
}

/// The figures plotted against each grouping axis: column, axis label, scale.
const PLOTTED: [(&str, &str, f64); 3] = [
    ("tip_error_mm.rms", "tip RMS error, mm", 1.0),
    (
        "cycle.detection_delay_max_s",
        "largest detection delay of the run, ms",
        1e3,
    ),
    (
        "cycle.return_time_max_s",
        "longest return to adaptive mode of the run, s",
        1.0,
    ),
];

/// `s` with every character other than a letter, a digit, `.`, `-` and `_` made `_`.
fn file_part(s: &str) -> String {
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

/// `plots/FIGURE-by-AXIS.svg`: a box plot of each plotted figure over the values of each
/// grouping axis (the other axes pooled), for the figures some row has.
pub fn write_plots(dir: &Path, header: &SweepHeader, rows: &[Row]) -> Result<(), CliError> {
    let plots = dir.join("plots");
    for axis in &header.group_by {
        let mut values: Vec<Value> = vec![];
        for r in rows {
            let v = r.get(axis).cloned().unwrap_or(Value::Null);
            if !values.contains(&v) {
                values.push(v);
            }
        }
        for (col, label, scale) in PLOTTED {
            if !rows
                .iter()
                .any(|r| r.get(col).and_then(Value::as_f64).is_some())
            {
                continue;
            }
            let groups: Vec<sacm_report::BoxGroup> = values
                .iter()
                .map(|v| {
                    let mut x: Vec<f64> = rows
                        .iter()
                        .filter(|r| r.get(axis).unwrap_or(&Value::Null) == v)
                        .filter_map(|r| r.get(col).and_then(Value::as_f64))
                        .map(|x| scale * x)
                        .filter(|x| x.is_finite())
                        .collect();
                    x.sort_by(f64::total_cmp);
                    let q = |p| quantile(&x, p);
                    sacm_report::BoxGroup {
                        label: v.as_str().map_or(v.to_string(), String::from),
                        count: x.len(),
                        five: q(0.0)
                            .zip(q(0.25))
                            .zip(q(0.5))
                            .zip(q(0.75))
                            .zip(q(1.0))
                            .map(|((((a, b), c), d), e)| [a, b, c, d, e]),
                    }
                })
                .collect();
            std::fs::create_dir_all(&plots).map_err(|source| CliError::Write {
                path: plots.display().to_string(),
                source,
            })?;
            let path = plots.join(format!("{}-by-{}.svg", file_part(col), file_part(axis)));
            sacm_report::plot_boxes(
                &groups,
                &format!("{}: {label} by {axis}", header.name),
                label,
                &path,
            )?;
        }
    }
    Ok(())
}
