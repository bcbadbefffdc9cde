//! `sacm sweep` and `sacm sweep-merge`: the cases of a sweep file run in parallel, each
//! result kept in `cases/<id>.json` (a rerun skips what exists), the table
//! `results.parquet`, the groups' `summary.json`, and shards joined by `sweep-merge`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;
use rayon::prelude::*;
use sacm_io::sweep::{
    cases, column_order, load_sweep, run_case, summarize_groups, Case, Row, Shard,
};
use serde_json::{json, Value};

use crate::sweep_files::{read_json, read_rows, series_dir, write_atomic, SweepHeader};
use crate::CliError;

#[derive(Args)]
pub struct SweepArgs {
    /// The sweep file (.toml; docs/SWEEPS.md).
    pub sweep: String,
    /// Output directory (default: `out/sweep-<name>`).
    #[arg(long)]
    pub out: Option<String>,
    /// Run only the share I/N of the cases (I from 1 to N): every case whose index is I - 1
    /// modulo N. Join the shards' folders with `sacm sweep-merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override a base-scenario value in every case (before the axes), as for `sacm run`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
    /// Print the cases as JSON lines (each a plain record another engine can run) and exit.
    #[arg(long)]
    pub list_cases: bool,
    /// Run every case again, replacing the results found in the output folder (default:
    /// a case whose result exists is skipped).
    #[arg(long)]
    pub fresh: bool,
}

#[derive(Args)]
pub struct MergeArgs {
    /// The shards' output folders.
    #[arg(required = true)]
    pub dirs: Vec<String>,
    /// The merged folder (results.parquet, summary.json).
    #[arg(long)]
    pub out: String,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |source| CliError::Write {
        path: path.display().to_string(),
        source,
    }
}

/// Loads each distinct axis value's first case (parsing; the very first is resolved): a bad
/// key or value fails before hours of runs, naming the case.
fn check_cases(all: &[Case]) -> Result<(), CliError> {
    let mut seen: Vec<Vec<&toml::Value>> = vec![vec![]; all.first().map_or(0, |c| c.axes.len())];
    for c in all {
        let fresh = c
            .axes
            .iter()
            .enumerate()
            .any(|(a, (_, v))| !seen[a].contains(&v));
        if !fresh && c.index != 0 {
            continue;
        }
        for (a, (_, v)) in c.axes.iter().enumerate() {
            if !seen[a].contains(&v) {
                seen[a].push(v);
            }
        }
        let bad = |source: sacm_io::LoadError| CliError::Case {
            id: c.id.clone(),
            sets: c.sets.join(" "),
            source: Box::new(source),
        };
        let s = sacm_io::scenario::load_scenario(&c.scenario, &c.sets).map_err(bad)?;
        if c.index == 0 {
            // The first case is resolved too (every check of the scenario; a nominal run
            // when its disturbance needs one).
            sacm_io::resolve::resolve(&s).map_err(bad)?;
        }
    }
    Ok(())
}

pub fn sweep(a: &SweepArgs) -> Result<(), CliError> {
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::ALL);
    let mut spec = load_sweep(&a.sweep)?;
    spec.set.extend(a.sets.iter().cloned());
    let all = cases(&spec)?;
    if a.list_cases {
        for c in &all {
            outln!("{}", serde_json::to_string(c).expect("a case serialises"));
        }
        return Ok(());
    }
    check_cases(&all)?;
    let dir = PathBuf::from(
        a.out
            .clone()
            .unwrap_or_else(|| format!("out/sweep-{}", spec.name)),
    );
    let header = SweepHeader::new(&spec, &all);
    if a.fresh {
        for sub in ["cases", "series"] {
            let d = dir.join(sub);
            if d.exists() {
                std::fs::remove_dir_all(&d).map_err(io_err(&d))?;
            }
        }
    }
    std::fs::create_dir_all(dir.join("cases")).map_err(io_err(&dir))?;
    let header_path = dir.join("sweep.json");
    if header_path.exists() && !a.fresh {
        let old: SweepHeader = read_json(&header_path)?;
        if old.fingerprint != header.fingerprint {
            return Err(CliError::Arg {
                field: "--out".into(),
                value: dir.display().to_string(),
                expected: format!(
                    "a folder of this sweep (it holds results of another: sweep '{}', {} cases); use another --out or --fresh",
                    old.name, old.case_count
                ),
            });
        }
    }
    write_atomic(
        &header_path,
        &serde_json::to_string_pretty(&header).expect("json"),
    )?;
    let mine: Vec<&Case> = all.iter().filter(|c| shard.contains(c)).collect();
    let done = |c: &Case| -> Option<Row> {
        if a.fresh {
            return None;
        }
        let v: Value = read_json(&dir.join("cases").join(format!("{}.json", c.id))).ok()?;
        (v["fingerprint"] == header.fingerprint.as_str()
            && serde_json::from_value::<Case>(v["case"].clone()).ok()? == *c)
            .then(|| v["row"].as_object().cloned())
            .flatten()
    };
    let mut rows: Vec<Option<Row>> = mine.iter().map(|c| done(c)).collect();
    let pending: Vec<usize> = (0..mine.len()).filter(|&k| rows[k].is_none()).collect();
    errln!(
        "sweep {}: {} cases{}, {} to run, {} already done",
        spec.name,
        mine.len(),
        if shard == Shard::ALL {
            String::new()
        } else {
            format!(" (shard {}/{} of {})", shard.index, shard.count, all.len())
        },
        pending.len(),
        mine.len() - pending.len()
    );
    let bar = (std::io::stderr().is_terminal() && std::env::var_os("CI").is_none()).then(|| {
        let b = indicatif::ProgressBar::new(pending.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases, {per_sec}, ETA {eta} {msg}",
            )
            .expect("template"),
        );
        b
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Arg {
            field: "--jobs".into(),
            value: format!("{:?}", a.jobs),
            expected: format!("a thread count the system grants ({e})"),
        })?;
    let results: Vec<Result<(usize, Row), CliError>> = pool.install(|| {
        pending
            .par_iter()
            .map(|&k| {
                let c = mine[k];
                let run = run_case(c, &spec.success);
                if spec.series {
                    if let Some(r) = &run.report {
                        let d = series_dir(&dir, c);
                        std::fs::create_dir_all(&d).map_err(io_err(&d))?;
                        sacm_report::write_parquet(
                            &r.recorded_tape(),
                            d.join("timeseries.parquet"),
                        )?;
                    }
                }
                let text = serde_json::to_string_pretty(
                    &json!({"fingerprint": header.fingerprint, "case": c, "row": run.row}),
                )
                .expect("json");
                write_atomic(&dir.join("cases").join(format!("{}.json", c.id)), &text)?;
                if let Some(b) = &bar {
                    b.inc(1);
                    b.set_message(format!(
                        "case {} {}",
                        c.id,
                        run.row["status"].as_str().unwrap_or("")
                    ));
                }
                Ok((k, run.row))
            })
            .collect()
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for r in results {
        let (k, row) = r?;
        rows[k] = Some(row);
    }
    let rows: Vec<Row> = rows
        .into_iter()
        .map(|r| r.expect("every case ran"))
        .collect();
    write_results(&dir, &header, &rows)
}

/// `results.parquet` and `summary.json` of `rows` (in case order), and the groups printed.
fn write_results(dir: &Path, header: &SweepHeader, rows: &[Row]) -> Result<(), CliError> {
    let columns = column_order(rows, &header.axes);
    crate::sweep_files::write_via_temporary(&dir.join("results.parquet"), |tmp| {
        Ok(sacm_report::write_rows_parquet(rows, &columns, tmp)?)
    })?;
    let groups = summarize_groups(rows, &header.group_by);
    let by_status = |s: &str| rows.iter().filter(|r| r["status"] == s).count();
    let summary = json!({
        "sweep": header.name,
        "cases": rows.len(),
        "of": header.case_count,
        "status": {
            "ok": by_status("ok"), "diverged": by_status("diverged"), "failed": by_status("failed"),
            "error": by_status("error"), "panicked": by_status("panicked"),
        },
        "group_by": header.group_by,
        "groups": groups,
    });
    write_atomic(
        &dir.join("summary.json"),
        &(serde_json::to_string_pretty(&summary).expect("json") + "\n"),
    )?;
    crate::sweep_files::write_plots(dir, header, rows)?;
    crate::sweep_files::print_groups(&groups);
    outln!(
        "{} cases of {} -> {}",
        rows.len(),
        header.case_count,
        dir.display()
    );
    Ok(())
}

/// `sacm sweep-merge`: the shards' rows joined (each case once; a case in two shards must
/// have the same row), checked complete, and written as the unsharded sweep writes them.
pub fn merge(a: &MergeArgs) -> Result<(), CliError> {
    let mut header: Option<SweepHeader> = None;
    let mut rows: std::collections::BTreeMap<usize, Row> = Default::default();
    for d in &a.dirs {
        let d = Path::new(d);
        let h: SweepHeader = read_json(&d.join("sweep.json"))?;
        if let Some(first) = &header {
            if first.fingerprint != h.fingerprint {
                return Err(CliError::Arg {
                    field: "sweep-merge folder".into(),
                    value: d.display().to_string(),
                    expected: format!(
                        "a shard of sweep '{}' (it holds sweep '{}', another case list)",
                        first.name, h.name
                    ),
                });
            }
        }
        for (k, row) in read_rows(d, &h)? {
            if let Some(old) = rows.get(&k) {
                if *old != row {
                    return Err(CliError::Arg {
                        field: format!("case {k}"),
                        value: d.display().to_string(),
                        expected: "the same result in every shard that ran it".into(),
                    });
                }
            }
            rows.insert(k, row);
        }
        header.get_or_insert(h);
    }
    let header = header.expect("at least one folder (clap)");
    let missing: Vec<usize> = (0..header.case_count)
        .filter(|k| !rows.contains_key(k))
        .collect();
    if !missing.is_empty() {
        return Err(CliError::Arg {
            field: "sweep-merge".into(),
            value: format!(
                "{} of {} cases missing (first: {:?})",
                missing.len(),
                header.case_count,
                &missing[..missing.len().min(5)]
            ),
            expected: "every shard's folder".into(),
        });
    }
    let out = PathBuf::from(&a.out);
    std::fs::create_dir_all(&out).map_err(io_err(&out))?;
    write_atomic(
        &out.join("sweep.json"),
        &serde_json::to_string_pretty(&header).expect("json"),
    )?;
    let rows: Vec<Row> = rows.into_values().collect();
    write_results(&out, &header, &rows)
}
