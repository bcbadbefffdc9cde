//! `sacm identify` and `sacm replay` on logs written by `sacm run` (known truth).

mod common;

use common::sacm;
use sacm_core::estimation::{FrictionColumns, Parameterization, Unknowns};
use serde_json::Value;

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sacm-identify-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ur5() -> String {
    format!(
        "{}/../../models/urdf/ur5/ur5.urdf",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Runs the switching-cycle scenario without events on `model` with `sets`, into `d/run`.
fn run(d: &std::path::Path, model: &str, sets: &[&str]) {
    let run = d.join("run");
    let m = format!("model.name=\"{model}\"");
    let mut args = vec![
        "run",
        "switching-cycle",
        "--set",
        &m,
        "--set",
        "event=[]",
        "--set",
        "output.plots=false",
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(["--out", run.to_str().unwrap()]);
    let (code, _, err) = sacm(&args);
    assert_eq!(code, 0, "{err}");
}

/// `sacm identify` on `d/run/log.parquet` into `d/id`; the report.
fn identify(d: &std::path::Path, model: &str, extra: &[&str]) -> Value {
    let out = d.join("id");
    let log = d.join("run/log.parquet");
    let mut args = vec![
        "identify",
        "--model",
        model,
        "--log",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let (code, stdout, err) = sacm(&args);
    assert_eq!(code, 0, "{err}");
    println!("{stdout}");
    json(&out.join("identification.json"))
}

/// The plant's model (the URDF as loaded) and its true base parameters, friction included,
/// by name (`estimate = "all"`).
fn truth(model: &str) -> (sacm_core::Model, Vec<(String, f64)>) {
    let m = sacm_io::load_model(model, &[]).unwrap();
    let friction = FrictionColumns {
        viscous: true,
        coulomb: true,
    };
    let par = Parameterization::new(&m, &Unknowns::AllBodies, friction).unwrap();
    let mut theta = vec![0.0; par.count()];
    par.theta_of(&m, &mut theta);
    let named = par.names().iter().cloned().zip(theta).collect();
    (m, named)
}

/// The true value of a reported base parameter.
fn truth_of(truth: &[(String, f64)], b: &Value) -> f64 {
    let name = b["name"].as_str().unwrap();
    truth.iter().find(|(n, _)| n == name).unwrap().1
}

/// The relative error `||theta - theta*|| / ||theta*||` of the plain fit (base parameters,
/// friction, offsets) against the plant's truth, and the report's bound of it.
fn error_and_bound(model: &str, id: &Value) -> (f64, f64) {
    let (m, truth) = truth(model);
    let (mut err, mut norm) = (0.0, 0.0);
    for b in id["base_parameters"].as_array().unwrap() {
        let t = truth_of(&truth, b);
        err += (b["value"].as_f64().unwrap() - t).powi(2);
        norm += t * t;
    }
    for (kind, col) in [("viscous", 0), ("coulomb", 1)] {
        for joint in m.joints() {
            let v = id["friction"][kind][&joint.name].as_f64().unwrap();
            let t = [joint.friction.viscous, joint.friction.coulomb][col];
            err += (v - t).powi(2);
            norm += t * t;
        }
    }
    for joint in m.joints() {
        err += id["offsets"][&joint.name].as_f64().unwrap().powi(2);
    }
    (
        (err / norm).sqrt(),
        id["error_bound_if_model_true"].as_f64().unwrap(),
    )
}

/// A noise-free log of a persistently exciting run (the UR5 following the default exciting
/// trajectory, ideal sensors, no disturbance): the base parameters, friction and offsets to
/// the least-squares perturbation bound the report derives from the given (true) model's
/// residual, which is the kernel-matched discretisation error of the accelerations (the
/// aim is 1e-6; this run gives about 1.0e-6, printed).
#[test]
fn noise_free_log_gives_the_base_parameters() {
    let d = dir("noise-free");
    run(&d, &ur5(), &[]);
    let id = identify(&d, &ur5(), &["--no-consistent"]);
    assert!(
        id["filter"]["cutoff_hz"].is_null(),
        "a noise-free log is not filtered"
    );
    let (err, bound) = error_and_bound(&ur5(), &id);
    println!("relative error {err:e}, bound {bound:e}");
    assert!(err <= bound, "{err} > {bound}");
}

/// Realistic sensors (quantised encoders, the drive's filtered velocity, which lags: the
/// positions' derivative is used instead). The error is the sensors' noise through the filter:
/// each base parameter within `z` of its reported standard deviation, `z` the normal quantile
/// at which any of the `p` parameters exceeds it with probability 1e-3 (Bonferroni).
#[test]
fn realistic_sensor_log_gives_the_base_parameters_within_their_deviations() {
    let d = dir("realistic");
    run(&d, &ur5(), &["sensors.kind=\"realistic\""]);
    let id = identify(&d, &ur5(), &["--no-consistent"]);
    assert_eq!(id["filter"]["velocity_from_log"], Value::Bool(false));
    let cutoff = id["filter"]["cutoff_hz"].as_f64().unwrap();
    assert!(cutoff > 1.0 && cutoff < 100.0, "{cutoff}");
    let (_, truth) = truth(&ur5());
    let base = id["base_parameters"].as_array().unwrap();
    let z = sacm_core::stats::normal_upper_quantile(1e-3 / (2.0 * base.len() as f64));
    let mut worst: f64 = 0.0;
    for b in base {
        let e = (b["value"].as_f64().unwrap() - truth_of(&truth, b)) / b["std"].as_f64().unwrap();
        worst = worst.max(e.abs());
    }
    let (err, _) = error_and_bound(&ur5(), &id);
    println!("relative error {err:e}; worst |error| / std {worst:.2} (z = {z:.2})");
    assert!(worst <= z, "{worst} > {z}");
}

/// `sacm replay` over a run's own log gives the run's switches, each within one control
/// period (the default switching cycle: payload changes, a disturbance, acceleration sensors).
#[test]
fn replay_of_a_runs_log_reproduces_its_switches() {
    let d = dir("replay");
    let run = d.join("run");
    let (code, _, err) = sacm(&[
        "run",
        "switching-cycle",
        "--set",
        "output.plots=false",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let out = d.join("replay");
    let (code, stdout, err) = sacm(&[
        "replay",
        "switching-cycle",
        "--model",
        "thesis-arm-5.40",
        "--log",
        run.join("log.parquet").to_str().unwrap(),
        "--set",
        "output.plots=false",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    println!("{stdout}");
    let switches = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .filter(|e| e["kind"] == "controller:switch")
            .map(|e| e["t"].as_f64().unwrap())
            .collect()
    };
    let ran = switches(&json(&run.join("events.json")));
    let replayed = switches(&json(&out.join("events.json")));
    assert!(ran.len() >= 4, "{ran:?}");
    assert_eq!(ran.len(), replayed.len(), "{ran:?} vs {replayed:?}");
    let period = 1e-3;
    for (a, b) in ran.iter().zip(&replayed) {
        assert!(
            (a - b).abs() <= period * (1.0 + 1e-9),
            "{ran:?} vs {replayed:?}"
        );
    }
}

/// A 1.5 kg point mass attached to the UR5's tip at (0.03, -0.02, 0.05) m, realistic sensors,
/// `--estimate payload`: its mass and first moment within `z` of their deviations (as
/// above), and the identified URDF carries it as a link fixed to the tip.
#[test]
fn the_payload_is_identified_and_exported() {
    let d = dir("payload");
    run(
        &d,
        &ur5(),
        &[
            "event=[{kind=\"attach\", t=0.0, name=\"box\", mass=1.5, position=[0.03,-0.02,0.05]}]",
            "sensors.kind=\"realistic\"",
        ],
    );
    let id = identify(&d, &ur5(), &["--estimate", "payload"]);
    let truth = [
        ("payload.m", 1.5),
        ("payload.mc_x", 0.045),
        ("payload.mc_y", -0.03),
        ("payload.mc_z", 0.075),
    ];
    let base = id["base_parameters"].as_array().unwrap();
    let z = sacm_core::stats::normal_upper_quantile(1e-3 / (2.0 * base.len() as f64));
    for (name, t) in truth {
        let b = base.iter().find(|b| b["name"] == name).unwrap();
        let (v, s) = (b["value"].as_f64().unwrap(), b["std"].as_f64().unwrap());
        assert!((v - t).abs() <= z * s, "{name}: {v} vs {t} (std {s})");
    }
    let urdf = std::fs::read_to_string(d.join("id/ur5.identified.urdf")).unwrap();
    assert!(
        urdf.contains("<link name=\"sacm_payload\">")
            && urdf.contains("<parent link=\"wrist_3_link\"/>")
    );
    // Loading it gives the consistent fit's tip body (the payload merged into it).
    let m = sacm_io::load_model(d.join("id/ur5.identified.urdf").to_str().unwrap(), &[]).unwrap();
    let body = &id["consistent"]["bodies"][0];
    let b = m.body_index(body["body"].as_str().unwrap()).unwrap();
    let loaded = m.inertia(b).parameters();
    for (k, v) in body["parameters"].as_array().unwrap().iter().enumerate() {
        let v = v.as_f64().unwrap();
        assert!(
            (loaded[k] - v).abs() <= 1e-9 * (1.0 + v.abs()),
            "{k}: {} vs {v}",
            loaded[k]
        );
    }
}

/// Noisy positions (realistic sensors with 1e-3 rad of noise): the consistent fit's held-out
/// residual within 10 % of the plain fit's on every joint, its bodies physically consistent,
/// the weighted fit no worse than ordinary least squares; the identified URDF reloads to the
/// consistent fit's bodies and friction.
#[test]
fn the_consistent_fit_is_feasible_and_close_to_the_plain_one() {
    let d = dir("consistent");
    run(
        &d,
        &ur5(),
        &["sensors.kind=\"realistic\"", "sensors.noise_q=1e-3"],
    );
    let id = identify(&d, &ur5(), &[]);
    let plain = id["test_residual_rms"].as_array().unwrap();
    let consistent = id["consistent_test_residual_rms"].as_array().unwrap();
    let ols = id["ols_test_residual_rms"].as_array().unwrap();
    for j in 0..plain.len() {
        let (p, c, o) = (
            plain[j].as_f64().unwrap(),
            consistent[j].as_f64().unwrap(),
            ols[j].as_f64().unwrap(),
        );
        assert!(c <= 1.1 * p, "joint {j}: consistent {c} vs plain {p}");
        assert!(
            p <= o * (1.0 + 1e-9),
            "joint {j}: weighted {p} vs ordinary {o}"
        );
    }
    for e in id["consistent"]["min_pseudo_inertia_eigenvalue"]
        .as_array()
        .unwrap()
    {
        assert!(e.as_f64().unwrap() > 0.0);
    }
    let m = sacm_io::load_model(d.join("id/ur5.identified.urdf").to_str().unwrap(), &[]).unwrap();
    for body in id["consistent"]["bodies"].as_array().unwrap() {
        let b = m.body_index(body["body"].as_str().unwrap()).unwrap();
        let loaded = m.inertia(b).parameters();
        for (k, v) in body["parameters"].as_array().unwrap().iter().enumerate() {
            let v = v.as_f64().unwrap();
            assert!(
                (loaded[k] - v).abs() <= 1e-9 * (1.0 + v.abs()),
                "{}: {k}: {} vs {v}",
                body["body"],
                loaded[k]
            );
        }
    }
    for j in m.joints() {
        let v = id["consistent"]["friction"]["viscous"][&j.name]
            .as_f64()
            .unwrap();
        assert!(
            (j.friction.viscous - v).abs() <= 1e-12 * (1.0 + v.abs()),
            "{}",
            j.name
        );
    }
}

/// Bad logs and arguments: a clear error naming the column or the option, exit code 1.
#[test]
fn bad_logs_name_what_is_wrong() {
    let d = dir("bad");
    let csv = d.join("log.csv");
    let out = d.join("o");
    // `sacm identify` of the thesis arm on `text` with `extra` options: its stderr, after
    // checking it failed.
    let fails = |text: &str, extra: &[&str]| -> String {
        std::fs::write(&csv, text).unwrap();
        let mut args = vec![
            "identify",
            "--model",
            "thesis-arm",
            "--log",
            csv.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = sacm(&args);
        assert_ne!(code, 0, "{text}: {extra:?}");
        err
    };
    let err = fails("t,q1,q2,q3,tau1,tau2\n0,0,0,0,1,1\n", &[]);
    assert!(err.contains("tau3") && err.contains("missing"), "{err}");
    let err = fails("t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,1,1,x\n", &[]);
    assert!(
        err.contains("line 2") && err.contains("tau3") && err.contains("'x'"),
        "{err}"
    );
    let good = "t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,1,1,1\n";
    let err = fails(good, &["--column", "joint1=q1"]);
    assert!(err.contains("joint1=q1"), "{err}");
    let err = fails(good, &["--cutoff=-3"]);
    assert!(err.contains("cutoff") && err.contains("'-3'"), "{err}");
    // A log of another (larger) arm: its extra joint is named.
    let err = fails(
        "t,q1,q2,q3,q4,tau1,tau2,tau3,tau4\n0,0,0,0,0,1,1,1,1\n",
        &[],
    );
    assert!(err.contains("q4"), "{err}");
    // Too short for the stencils: the length is named.
    let err = fails(
        "t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,1,1,1\n0.001,0,0,0,1,1,1\n",
        &[],
    );
    assert!(err.contains("samples") || err.contains("length"), "{err}");
}

/// The same log as CSV under other names and units (degrees, mN m, ms, joint names of the
/// user's own) read back with `--column`, `--degrees`, `--torque-scale`, `--time-scale` and
/// `--torque-timing`: the base parameters within the perturbation bound, as from the Parquet
/// file (a wrong name or unit would be far outside it).
#[test]
fn a_csv_log_with_other_names_and_units_gives_the_same_fit() {
    let d = dir("csv");
    run(&d, &ur5(), &["duration=12.0"]);
    let parquet = identify(&d, &ur5(), &["--no-consistent"]);
    let m = sacm_io::load_model(&ur5(), &[]).unwrap();
    let prismatic: Vec<bool> = m.joints().iter().map(|j| j.kind.is_prismatic()).collect();
    let log =
        sacm_report::read_robot_log(&d.join("run/log.parquet"), &prismatic, &Default::default())
            .unwrap();
    let n = m.dof();
    let mut header = vec!["time_ms".to_string()];
    let mut args: Vec<String> = vec!["--column".into(), "time_ms=t".into()];
    for i in 1..=n {
        header.push(format!("pos{i}_deg"));
        args.extend(["--column".into(), format!("pos{i}_deg=q{i}")]);
    }
    for i in 1..=n {
        header.push(format!("torque{i}_mNm"));
        args.extend(["--column".into(), format!("torque{i}_mNm=tau{i}")]);
    }
    let mut text = header.join(",") + "\n";
    for k in 0..log.len() {
        let mut row = vec![format!("{:?}", log.t[k] * 1e3)];
        row.extend((0..n).map(|j| format!("{:?}", log.q[j][k].to_degrees())));
        row.extend((0..n).map(|j| format!("{:?}", log.tau[j][k] * 1e3)));
        text += &(row.join(",") + "\n");
    }
    let csv = d.join("log.csv");
    std::fs::write(&csv, text).unwrap();
    let out = d.join("id-csv");
    let ur5 = ur5();
    let mut a: Vec<&str> = vec![
        "identify",
        "--model",
        &ur5,
        "--log",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-consistent",
        "--degrees",
        "--torque-scale",
        "0.001",
        "--time-scale",
        "0.001",
        "--torque-timing",
        "zero-order-hold",
    ];
    a.extend(args.iter().map(|s| s.as_str()));
    let (code, _, err) = sacm(&a);
    assert_eq!(code, 0, "{err}");
    let from_csv = json(&out.join("identification.json"));
    // No velocity column: differentiated from the positions. Within the bound of its own
    // (the true model's residual), as the Parquet file's fit is.
    assert_eq!(from_csv["filter"]["velocity_from_log"], Value::Bool(false));
    let (err, bound) = error_and_bound(&ur5, &from_csv);
    let (err_pq, bound_pq) = error_and_bound(&ur5, &parquet);
    println!("CSV: {err:e} (bound {bound:e}); Parquet: {err_pq:e} (bound {bound_pq:e})");
    assert!(err <= bound, "{err} > {bound}");
}

/// A built-in arm (no source file to edit): the identified URDF is the model written out,
/// with the consistent fit's last body; loading it gives that body.
#[test]
fn a_builtin_arm_gets_its_identified_urdf_written_out() {
    let d = dir("builtin");
    run(&d, "thesis-arm-5.40", &["duration=12.0"]);
    let id = identify(&d, "thesis-arm-5.40", &["--estimate", "last-body"]);
    let text = std::fs::read_to_string(d.join("id/thesis-arm-5.40.identified.urdf")).unwrap();
    let opts = sacm_io::urdf::UrdfOptions {
        allow_triangle_violations: true,
        ..Default::default()
    };
    let m = sacm_io::urdf::load_urdf_str(&text, "identified", &opts).unwrap();
    let body = &id["consistent"]["bodies"][0];
    let b = m.body_index(body["body"].as_str().unwrap()).unwrap();
    let loaded = m.inertia(b).parameters();
    for (k, v) in body["parameters"].as_array().unwrap().iter().enumerate() {
        let v = v.as_f64().unwrap();
        assert!(
            (loaded[k] - v).abs() <= 1e-9 * (1.0 + v.abs()),
            "{k}: {} vs {v}",
            loaded[k]
        );
    }
}
