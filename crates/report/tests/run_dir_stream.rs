//! A run's folder written as the rows arrive (`RunDirStream`, a chunk at a time from a tape
//! that holds only that chunk, as a streamed run hands them) is the finished run's folder
//! (`write_run_dir`), and `record_every` keeps every k-th row in the files only.

mod common;

use std::fs;
use std::path::Path;

use common::{events, out_dir, read_parquet, synthetic_tape_of};
use sacm_core::sim::tape::{RowSink, Tape};
use sacm_core::sim::{RunOutput, StopReason};
use sacm_report::{write_run_dir, CsvRule, Recording, RunDirStream, RunFiles, FIGURES};

/// 20 s at 1 kHz: long enough that the figures decimate (more than 8000 points a line).
fn output() -> RunOutput {
    RunOutput {
        stop: StopReason::Horizon,
        tape: synthetic_tape_of(20_000),
        events: events(),
        saturated_steps: vec![0; 3],
        control_period: 1e-3,
        counters: Default::default(),
    }
}

fn files<'a>(summary: &'a serde_json::Value, record_every: usize) -> RunFiles<'a> {
    RunFiles {
        name: "synthetic",
        scenario_toml: "name = \"synthetic\"\n",
        summary,
        csv: true,
        parquet: true,
        plots: true,
        record_every,
    }
}

/// Streams `out` into `dir` in chunks of `chunk` rows, each in a tape of its own.
fn stream(dir: &Path, out: &RunOutput, chunk: usize, record_every: usize) {
    let summary = serde_json::json!({"rows": out.tape.len()});
    let t = out.tape.column("t").unwrap();
    let mut s = RunDirStream::create(
        dir,
        Recording {
            csv: CsvRule::Always,
            parquet: true,
            plots: true,
            record_every,
            planned_rows: out.tape.len(),
            span: (t[0], t[t.len() - 1]),
        },
    )
    .unwrap();
    let cols: Vec<(String, String)> = out
        .tape
        .columns
        .iter()
        .map(|c| (c.name.clone(), c.unit.clone()))
        .collect();
    for start in (0..out.tape.len()).step_by(chunk) {
        let end = (start + chunk).min(out.tape.len());
        let mut part = Tape::with_columns(out.tape.joints.clone(), &cols, end - start);
        for r in start..end {
            let row: Vec<f64> = out.tape.columns.iter().map(|c| c.values[r]).collect();
            part.push_row(&row);
        }
        s.rows(&part, 0..part.len(), &out.events);
    }
    s.finish(&files(&summary, record_every), &out.events)
        .unwrap();
}

fn same_columns(a: &[Vec<f64>], b: &[Vec<f64>]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.len() == y.len()
                && x.iter()
                    .zip(y)
                    .all(|(u, v)| u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()))
        })
}

#[test]
fn a_run_dir_streamed_in_chunks_is_the_finished_runs() {
    let out = output();
    let summary = serde_json::json!({"rows": out.tape.len()});
    let whole = out_dir("stream-whole");
    write_run_dir(&whole, &files(&summary, 1), &out).unwrap();
    let parts = out_dir("stream-parts");
    stream(&parts, &out, 4096, 1);
    for f in [
        "timeseries.csv",
        "summary.json",
        "events.json",
        "scenario.toml",
    ] {
        assert_eq!(
            fs::read(whole.join(f)).unwrap(),
            fs::read(parts.join(f)).unwrap(),
            "{f}"
        );
    }
    for stem in FIGURES
        .iter()
        .filter(|s| whole.join(format!("{s}.svg")).exists())
    {
        let f = format!("{stem}.svg");
        assert_eq!(
            fs::read(whole.join(&f)).unwrap(),
            fs::read(parts.join(&f)).unwrap(),
            "{f}"
        );
    }
    for f in ["timeseries.parquet", "log.parquet"] {
        let (a, ma) = read_parquet(&whole.join(f));
        let (b, mb) = read_parquet(&parts.join(f));
        assert!(same_columns(&a, &b), "{f}");
        assert_eq!(ma, mb, "{f}'s metadata");
        assert_eq!(a[0].len(), out.tape.len());
    }
}

#[test]
fn record_every_keeps_every_kth_row_in_the_files_only() {
    let out = output();
    let all = out_dir("stream-every-1");
    stream(&all, &out, 1000, 1);
    let some = out_dir("stream-every-7");
    stream(&some, &out, 1000, 7);
    let (cols, meta) = read_parquet(&some.join("timeseries.parquet"));
    let t = out.tape.column("t").unwrap();
    let kept: Vec<f64> = t.iter().step_by(7).copied().collect();
    assert_eq!(cols[0], kept, "rows 0, 7, 14, ...");
    let csv = fs::read_to_string(some.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + kept.len());
    assert!(!meta.contains_key("sacm.torque_timing"));
    // The log's torque is a sample of the held torque, not held over each recorded row.
    let (log, log_meta) = read_parquet(&some.join("log.parquet"));
    assert_eq!(log[0], kept);
    assert_eq!(log_meta["sacm.torque_timing"], "sampled");
    let (_, full_meta) = read_parquet(&all.join("log.parquet"));
    assert_eq!(full_meta["sacm.torque_timing"], "zero-order-hold");
    // The figures see every row whatever is recorded.
    for stem in ["joint_tracking", "tip_path_error"] {
        let f = format!("{stem}.svg");
        assert_eq!(
            fs::read(all.join(&f)).unwrap(),
            fs::read(some.join(&f)).unwrap(),
            "{f}"
        );
    }
}
