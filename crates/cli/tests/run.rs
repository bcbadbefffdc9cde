//! `sacm run`, `sacm list`, `sacm bench sim`: outputs, determinism, divergence, bad input.

mod common;

use common::sacm;
use std::path::{Path, PathBuf};

use serde_json::Value;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sacm-run-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn files(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn list_names_the_builtins() {
    let (code, out, _) = sacm(&["list"]);
    assert_eq!(code, 0);
    for name in ["ct-tracking", "ct-payload-drop", "pd-regulation"] {
        assert!(out.contains(name), "{out}");
    }
}

#[test]
fn a_run_writes_every_output_and_the_same_seed_gives_identical_bytes() {
    let (a, b) = (dir("a"), dir("b"));
    for d in [&a, &b] {
        let (code, out, err) = sacm(&[
            "run",
            "ct-payload-drop",
            "--out",
            d.to_str().unwrap(),
            "--set",
            "duration=2.0",
            "--set",
            "disturbance.amplitude_percent=5",
        ]);
        assert_eq!(code, 0, "{out}{err}");
        assert!(out.contains("payload-change"), "{out}");
    }
    let names = files(&a);
    for f in [
        "scenario.toml",
        "summary.json",
        "events.json",
        "timeseries.csv",
        "timeseries.parquet",
        "joint_tracking.svg",
        "joint_tracking.png",
        "servo_errors.png",
        "tip_path_error.png",
        "torques.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
    }
    assert_eq!(names, files(&b));
    for f in &names {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between identical runs"
        );
    }
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stop"]["reason"], "horizon");
    assert_eq!(summary["events"][0]["kind"], "payload-change");
    assert!(summary["events"][0]["max_deviation_mm"].as_f64().unwrap() > 0.0);
    let resolved = std::fs::read_to_string(a.join("scenario.toml")).unwrap();
    assert!(
        resolved.contains("reference_torque")
            && resolved.contains("integration_hz")
            && resolved.contains("seed"),
        "{resolved}"
    );
    let csv = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        2002,
        "header + 2001 rows at 1 kHz over 2 s"
    );
}

#[test]
fn a_diverging_run_stops_writes_what_it_has_and_exits_non_zero() {
    let d = dir("div");
    let (code, _, err) = sacm(&[
        "run",
        "pd-regulation",
        "--out",
        d.to_str().unwrap(),
        // A divergence bound the regulation's first motion exceeds (gains unstable at the
        // control rate are refused before the run, below).
        "--set",
        "limits.max_velocity=0.05",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("diverged at t = "), "{err}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stop"]["reason"], "diverged");
    let t = summary["stop"]["t"].as_f64().unwrap();
    assert!(t > 0.0 && t < 5.0);
    let rows = std::fs::read_to_string(d.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(
        rows,
        (t * 1000.0).round() as usize,
        "rows up to the stop are kept"
    );
    let events: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("events.json")).unwrap()).unwrap();
    assert_eq!(events.as_array().unwrap().last().unwrap()["kind"], "stop");
}

#[test]
fn dump_scenario_spells_out_every_default() {
    let (code, out, err) = sacm(&["run", "--dump-scenario"]);
    assert_eq!(code, 0, "{err}");
    for key in [
        "name = \"switching-cycle\"",
        "servo_tolerance = 0.15",
        "residual_factor = 3.0",
        "seed = 1",
        "control_hz = 1000.0",
        "integration_hz = 1000.0",
        "[sensors]",
        "[metrics]",
        "max_velocity",
    ] {
        assert!(out.contains(key), "{key} missing from\n{out}");
    }
}

#[test]
fn bad_scenarios_exit_non_zero_naming_the_problem() {
    let f = std::env::temp_dir().join(format!("sacm-bad-{}.toml", std::process::id()));
    std::fs::write(&f, "name = \"x\"\nduration = 1.0\nspeed = 3\n").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", "no-such-scenario"], "no-such-scenario"),
        (vec!["run", f.to_str().unwrap()], "line"),
        (
            vec!["run", "ct-tracking", "--set", "rates.control_hz=-5"],
            "rates.control_hz",
        ),
        (
            vec!["run", "ct-tracking", "--set", "rates.integration_hz=1500"],
            "whole number of integration steps",
        ),
        (vec!["bench", "sim", "nope"], "nope"),
        (
            vec!["run", "ct-tracking", "--set", "output.record_every=0"],
            "output.record_every",
        ),
    ];
    for (args, needle) in cases {
        let (code, _, err) = sacm(&args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    let _ = std::fs::remove_file(&f);
}

#[test]
fn bench_sim_prints_the_real_time_factor() {
    let (code, out, err) = sacm(&["bench", "sim", "pd-regulation", "--reps", "1"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    let factor = |line: &str| -> f64 {
        line.strip_prefix("real-time factor ")
            .and_then(|r| r.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("not a real-time factor line: {line}"))
    };
    assert!(factor(lines[0]) > 0.0);
    // The thesis arm has generated kernels: the generic recursions are timed as well.
    assert_eq!(lines.len(), 2, "{out}");
    assert!(lines[1].contains("generic recursions"), "{out}");
    assert!(factor(lines[1]) > 0.0);
    // Without them there is one line.
    let (code, out, err) = sacm(&[
        "bench",
        "sim",
        "pd-regulation",
        "--reps",
        "1",
        "--set",
        "model.kernels=\"generic\"",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1, "{out}");
}

/// Issue 4: a PD + estimator run reports identification time, steady-state estimate error
/// and its spread, and the controller's counters; the estimate and the truth are recorded.
#[test]
fn summary_reports_identification_of_the_payload() {
    let d = dir("ident");
    let (code, out, err) = sacm(&[
        "run",
        "pd-ls-large",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "duration=3.0",
        "--set",
        "controller.estimator.kind=\"torque\"",
        "--set",
        "controller.estimator.friction=\"coulomb\"",
        "--set",
        "controller.estimator.discretisation=\"increments\"",
        "--set",
        "output.plots=false",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("link3.m: estimate"), "{out}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let ids = s["identification"].as_array().unwrap();
    assert_eq!(ids.len(), 10 + 3, "10 base parameters + 3 Coulomb columns");
    let m = ids.iter().find(|i| i["param"] == "link3.m").unwrap();
    assert_eq!(m["truth"].as_f64().unwrap(), 25.0);
    assert_eq!(m["unit"], "kg");
    let t = m["identification_time_s"]
        .as_f64()
        .expect("identified within 3 s");
    assert!(t > 0.0 && t < 3.0, "{t}");
    assert!(m["steady_error_spread"].as_f64().unwrap() >= 0.0);
    assert!(s["controller_counters"]["guard_actions"].is_u64());
    let csv = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("hat_link3.m") && header.contains("true_link3.m"),
        "{header}"
    );
    let (code, out, _) = sacm(&["list"]);
    assert_eq!(code, 0);
    assert!(out.contains("adaptive-identification-medium") && out.contains("pd-ls-very-large"));
}

/// Determinism with adaptation: the same adaptive scenario and seed (composite law, 5 %
/// disturbance) give byte-identical summaries and time series.
#[test]
fn an_adaptive_run_is_deterministic() {
    let mut outputs = Vec::new();
    for k in 0..2 {
        let d = dir(&format!("adaptive-det-{k}"));
        let (code, _, err) = sacm(&[
            "run",
            "adaptive-identification-medium",
            "--out",
            d.to_str().unwrap(),
            "--set",
            "duration=2.5",
            "--set",
            "controller.law=\"composite\"",
            "--set",
            "output.plots=false",
        ]);
        assert_eq!(code, 0, "{err}");
        outputs.push((
            std::fs::read(d.join("summary.json")).unwrap(),
            std::fs::read(d.join("timeseries.csv")).unwrap(),
        ));
    }
    assert!(outputs[0] == outputs[1], "two runs differ");
    let csv = String::from_utf8(outputs[0].1.clone()).unwrap();
    assert!(csv.lines().next().unwrap().contains("hat_link3.m"));
}

/// Issue 5: the report says, for every figure the default does not beat, why (in the table's
/// JSON and under the Markdown table).
#[test]
fn reproduce_explains_every_figure_not_beaten() {
    let d = dir("reproduce-why");
    let out = d.to_string_lossy().into_owned();
    let (code, _, err) = sacm(&["reproduce", "--quick", "--out", &out]);
    assert_eq!(code, 0, "{err}");
    let rows: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("reproduction.json")).unwrap())
            .unwrap();
    let md = std::fs::read_to_string(d.join("REPRODUCTION.md")).unwrap();
    let mut not_beaten = 0;
    for r in rows.as_array().unwrap() {
        let why = r["why"].as_str();
        if r["better"] == Value::Bool(false) {
            not_beaten += 1;
            let why = why.unwrap_or_else(|| panic!("no reason: {r}"));
            assert!(why != "not analysed yet", "{r}");
            assert!(md.contains(why), "{why}");
        } else {
            assert!(why.is_none(), "{r}");
        }
    }
    assert!(
        not_beaten > 0,
        "the quick set has rows not beaten; the test must see one"
    );
    assert!(md.contains("## Where the default does not beat the thesis, and why"));
}

#[test]
fn gains_unstable_at_the_control_rate_are_refused_before_the_run() {
    let d = dir("unstable");
    let (code, _, err) = sacm(&[
        "run",
        "pd-regulation",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "controller.kp=[1e7, 1e7, 1e7]",
        "--set",
        "controller.kv=[1e5, 1e5, 1e5]",
        "--set",
        "rates.control_hz=100",
    ]);
    assert_ne!(code, 0, "{err}");
    assert!(
        err.contains("controller.kv[0]") && err.contains("100 Hz") && err.contains("joint 1"),
        "{err}"
    );
    assert!(!d.join("summary.json").exists(), "nothing ran");
}
