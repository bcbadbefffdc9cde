//! `sacm sweep` and `sacm sweep-merge` as a user runs them: shards as separate processes
//! merge into the unsharded table, a rerun skips what exists, a failing case is recorded
//! without stopping the sweep, and bad input is a clear error.

mod common;

use std::path::{Path, PathBuf};

use common::sacm;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sacm-sweep-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Three seeds x a good and a bad disturbance amplitude (the bad one fails at resolve).
fn sweep_file(dir: &Path) -> String {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        r#"scenario = "switching-cycle"
[[axis]]
key = "seed"
range = { from = 1, to = 3 }
[[axis]]
key = "disturbance.amplitude_percent"
values = [5.0, -1.0]
"#,
    )
    .unwrap();
    p.display().to_string()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn row(dir: &Path, id: &str) -> serde_json::Value {
    let v: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("cases").join(format!("{id}.json")))).unwrap();
    v["row"].clone()
}

#[test]
fn shards_run_as_separate_processes_merge_into_the_unsharded_table() {
    let d = tmp("shards");
    let f = sweep_file(&d);
    let whole = d.join("whole");
    let (code, out, err) = sacm(&["sweep", &f, "--out", whole.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(err.contains("6 cases, 6 to run"), "{err}");
    // The failing cases are recorded with their reason; the others ran to the horizon.
    for id in ["0", "2", "4"] {
        let r = row(&whole, id);
        assert_eq!(r["status"], "ok", "{r}");
        assert_eq!(r["cycle.complete"], true, "{r}");
    }
    for id in ["1", "3", "5"] {
        let r = row(&whole, id);
        assert_eq!(r["status"], "error");
        let why = r["reason"].as_str().unwrap();
        assert!(
            why.contains("disturbance.amplitude_percent") && why.contains("-1"),
            "{why}"
        );
    }
    let shards: Vec<PathBuf> = (1..=2).map(|i| d.join(format!("shard{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        let (code, out, err) = sacm(&[
            "sweep",
            &f,
            "--shard",
            &format!("{}/2", i + 1),
            "--out",
            s.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{out}{err}");
        assert!(err.contains("3 cases (shard"), "{err}");
    }
    let merged = d.join("merged");
    let mut args = vec!["sweep-merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    let (code, out, err) = sacm(&args);
    assert_eq!(code, 0, "{out}{err}");
    for f in ["results.parquet", "summary.json"] {
        assert!(
            read(&merged.join(f)) == read(&whole.join(f)),
            "the merged {f} differs from the unsharded one"
        );
    }
    // One shard alone is not the sweep.
    let (code, _, err) = sacm(&[
        "sweep-merge",
        shards[0].to_str().unwrap(),
        "--out",
        d.join("part").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("3 of 6 cases missing"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_rerun_skips_the_cases_whose_results_exist() {
    let d = tmp("resume");
    let f = sweep_file(&d);
    let o = d.join("o");
    let o_s = o.to_str().unwrap();
    assert_eq!(sacm(&["sweep", &f, "--out", o_s]).0, 0);
    let table = read(&o.join("results.parquet"));
    let (_, _, err) = sacm(&["sweep", &f, "--out", o_s]);
    assert!(err.contains("0 to run, 6 already done"), "{err}");
    std::fs::remove_file(o.join("cases").join("2.json")).unwrap();
    let (_, _, err) = sacm(&["sweep", &f, "--out", o_s]);
    assert!(err.contains("1 to run, 5 already done"), "{err}");
    assert!(
        read(&o.join("results.parquet")) == table,
        "the resumed table differs from the first"
    );
    // Another sweep in the same folder is refused.
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        "scenario = \"switching-cycle\"\n[[axis]]\nkey = \"seed\"\nvalues = [7]\n",
    )
    .unwrap();
    let (code, _, err) = sacm(&["sweep", other.to_str().unwrap(), "--out", o_s]);
    assert_eq!(code, 2);
    assert!(err.contains("another") && err.contains("--fresh"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_sweeps_are_clear_errors_before_any_case_runs() {
    let d = tmp("bad");
    let cases = [
        (
            "scenario = \"switching-cycle\"\n[[axis]]\nkey = \"sensor.kind\"\nvalues = [\"ideal\"]\n",
            "sensor",
        ),
        ("scenario = \"no-such-scenario\"\n", "no-such-scenario"),
        (
            "scenario = \"switching-cycle\"\n[[axis]]\nkey = \"seed\"\nrange = { from = 3, to = 1 }\n",
            "axis[0].range.to",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let p = d.join(format!("bad{k}.toml"));
        std::fs::write(&p, text).unwrap();
        let o = d.join(format!("o{k}"));
        let (code, out, err) = sacm(&["sweep", p.to_str().unwrap(), "--out", o.to_str().unwrap()]);
        assert_eq!(code, 2, "{out}{err}");
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!o.join("results.parquet").exists());
    }
    let (code, _, err) = sacm(&["sweep", "x.toml", "--shard", "3/2"]);
    assert_eq!(code, 2);
    assert!(err.contains("--shard"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn list_cases_prints_one_plain_record_per_case() {
    let d = tmp("list");
    let f = sweep_file(&d);
    let (code, out, err) = sacm(&["sweep", &f, "--list-cases"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[3]["index"], 3);
    assert_eq!(
        lines[3]["sets"],
        serde_json::json!(["seed=2", "disturbance.amplitude_percent=-1.0"])
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_merge_refuses_a_result_of_another_sweep() {
    let d = tmp("foreign");
    let f = sweep_file(&d);
    let a = d.join("a");
    assert_eq!(sacm(&["sweep", &f, "--out", a.to_str().unwrap()]).0, 0);
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        "scenario = \"switching-cycle\"\n[[axis]]\nkey = \"seed\"\nvalues = [7]\n",
    )
    .unwrap();
    let b = d.join("b");
    assert_eq!(
        sacm(&[
            "sweep",
            other.to_str().unwrap(),
            "--out",
            b.to_str().unwrap()
        ])
        .0,
        0
    );
    // A stray result of the first sweep in the second's folder.
    std::fs::copy(
        a.join("cases").join("3.json"),
        b.join("cases").join("3.json"),
    )
    .unwrap();
    let (code, _, err) = sacm(&[
        "sweep-merge",
        b.to_str().unwrap(),
        "--out",
        d.join("m").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("another sweep"), "{err}");
    // --fresh starts the folder over: the stray file is gone.
    assert_eq!(
        sacm(&[
            "sweep",
            other.to_str().unwrap(),
            "--fresh",
            "--out",
            b.to_str().unwrap()
        ])
        .0,
        0
    );
    assert!(!b.join("cases").join("3.json").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// Every committed sweep file loads and lists its cases (docs/ROBUSTNESS.md and
/// BENCHMARKS.md run them).
#[test]
fn the_committed_sweeps_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let (code, out, err) = sacm(&["sweep", p.to_str().unwrap(), "--list-cases"]);
        assert_eq!(code, 0, "{}: {err}", p.display());
        assert!(out.lines().count() > 0, "{}", p.display());
        n += 1;
    }
    assert!(n >= 5, "{n} sweep files");
}
