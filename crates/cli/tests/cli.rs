//! The `sacm` binary: outputs checked against the library, bad input reported without panics.
#![allow(clippy::needless_range_loop)]

mod common;

use common::sacm;

use sacm_core::dynamics::*;
use serde_json::Value;

fn tmp(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("sacm-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn model_show_prints_joints_masses_and_parameter_counts() {
    let (code, out, err) = sacm(&["model", "show", "thesis-arm"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("joint1") && out.contains("joint3") && out.contains("10.0000"),
        "{out}"
    );
    assert!(out.contains("inertial parameters: 30"));
    assert!(
        out.contains("base parameters, every body unknown: 15"),
        "{out}"
    );
    assert!(
        out.contains("only the last body ('link3') unknown: 10"),
        "{out}"
    );
    let urdf = format!(
        "{}/../../models/urdf/ur5/ur5.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let (code, out, _) = sacm(&["model", "show", &urdf]);
    assert_eq!(code, 0);
    assert!(
        out.contains("shoulder_pan_joint") && out.contains("(6 dof"),
        "{out}"
    );
}

#[test]
fn dynamics_writes_the_documented_schema_with_values_of_the_library() {
    let states = tmp(
        "states.json",
        r#"{"q": [[0.1, 0.5, -0.9], [1.0, -0.3, 1.2]], "qd": [[0.2, -0.1, 0.4], [0, 0, 0]], "qdd": [[1, 2, 3], [0, 0, 0]], "tau": [[5, 100, 20], [0, 150, 30]]}"#,
    );
    let out_path = tmp("out.json", "");
    let (code, _, err) = sacm(&[
        "dynamics",
        "--model",
        "thesis-arm-5.40",
        "--states",
        &states,
        "--output",
        &out_path,
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(doc["model"]["dof"], 3);
    assert_eq!(doc["model"]["joints"][2], "joint3");
    assert_eq!(doc["model"]["parameters"].as_array().unwrap().len(), 30);
    let s = &doc["states"][0];
    for key in [
        "tau",
        "mass_matrix",
        "gravity",
        "nonlinear_effects",
        "coriolis_matrix",
        "regressor",
        "kinetic_energy",
        "potential_energy",
        "qdd_forward",
    ] {
        assert!(!s[key].is_null(), "missing {key}");
    }
    assert_eq!(s["regressor"].as_array().unwrap().len(), 3);
    assert_eq!(s["regressor"][0].as_array().unwrap().len(), 30);
    // Same numbers as the library.
    let model = sacm_core::model::builtin::builtin("thesis-arm-5.40").unwrap();
    let mut ws = Workspace::new(&model);
    let mut tau = [0.0; 3];
    rnea(
        &model,
        &mut ws.rnea,
        &[0.1, 0.5, -0.9],
        &[0.2, -0.1, 0.4],
        &[1.0, 2.0, 3.0],
        &mut tau,
    )
    .unwrap();
    for i in 0..3 {
        assert_eq!(s["tau"][i].as_f64().unwrap(), tau[i]);
    }
    let mut qdd = [0.0; 3];
    aba(
        &model,
        &mut ws.aba,
        &[1.0, -0.3, 1.2],
        &[0.0; 3],
        &[0.0, 150.0, 30.0],
        &mut qdd,
    )
    .unwrap();
    assert_eq!(doc["states"][1]["qdd_forward"][1].as_f64().unwrap(), qdd[1]);
}

#[test]
fn bad_input_exits_non_zero_with_a_message_naming_it() {
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["model".into(), "show".into(), "no-such-arm".into()],
            "no-such-arm",
        ),
        (
            vec![
                "model".into(),
                "show".into(),
                tmp("bad.urdf", "<robot name='x'><link"),
            ],
            "malformed URDF",
        ),
        (
            vec![
                "model".into(),
                "show".into(),
                tmp(
                    "bad.toml",
                    "convention = \"standard\"\n[[link]]\ndh = [1, 2]\n",
                ),
            ],
            "link[0].dh",
        ),
        (
            vec![
                "dynamics".into(),
                "--model".into(),
                "thesis-arm".into(),
                "--states".into(),
                tmp(
                    "s.json",
                    r#"{"q": [[0, 0]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]]}"#,
                ),
            ],
            "q[0]",
        ),
        (
            vec![
                "dynamics".into(),
                "--model".into(),
                "thesis-arm".into(),
                "--states".into(),
                "/no/such.json".into(),
            ],
            "/no/such.json",
        ),
        (
            vec![
                "model".into(),
                "show".into(),
                "thesis-arm".into(),
                "--lock".into(),
                "joint1=0".into(),
            ],
            "--lock",
        ),
        (
            vec![
                "bench".into(),
                "dynamics".into(),
                "--states".into(),
                "0".into(),
            ],
            "positive",
        ),
    ];
    for (args, needle) in cases {
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let (code, _, err) = sacm(&a);
        assert_ne!(code, 0, "{a:?} should fail");
        assert!(
            err.contains(needle),
            "{a:?}: '{err}' should name '{needle}'"
        );
        assert!(!err.contains("panicked"), "{a:?} panicked: {err}");
    }
}

#[test]
fn bench_dynamics_prints_one_line_per_algorithm() {
    let (code, out, err) = sacm(&[
        "bench",
        "dynamics",
        "--model",
        "thesis-arm",
        "--states",
        "20",
        "--reps",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    for alg in ["rnea", "crba", "aba", "regressor", "fk", "jacobian"] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{alg} ")))
            .unwrap_or_else(|| panic!("no {alg} line in {out}"));
        let v: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(v > 0.0 && line.ends_with(" ns"));
    }
}

/// Issue "Faults and hostile input": a reader that closes the pipe early (`sacm model show |
/// head -1`) ends the command quietly with status 0 (it panicked with "failed printing to
/// stdout"). The pipe's read end is closed before the command starts, so its first write
/// fails, whatever the pipe's buffer.
#[test]
fn closed_stdout_pipe_exits_zero_without_a_message() {
    let run_dir = std::env::temp_dir().join(format!("sacm-cli-pipe-{}", std::process::id()));
    let run_out = run_dir.to_string_lossy().into_owned();
    let states = tmp(
        "pipe-states.json",
        r#"{"q": [[0.1, 0.5, -0.9]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]], "tau": [[0, 0, 0]]}"#,
    );
    let commands: Vec<Vec<&str>> = vec![
        vec!["model", "show"],
        vec!["model", "show", "puma560"],
        vec!["model", "list"],
        vec!["model", "structure", "thesis-arm"],
        vec!["list"],
        vec!["dynamics", "--model", "thesis-arm", "--states", &states],
        vec![
            "run",
            "pd-regulation",
            "--set",
            "duration=0.05",
            "--out",
            &run_out,
        ],
    ];
    for args in commands {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_sacm"))
            .args(&args)
            .env("CI", "1")
            .stdout(writer)
            .output()
            .expect("sacm runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?} printed on a closed pipe: {err}");
    }
    let _ = std::fs::remove_dir_all(&run_dir);
}

/// Issue "Faults and hostile input": hostile files through every loader of the command line
/// exit with status 2 and a message naming the file or the field, never a panic (the
/// generated cases of crates/io/tests/hostile.rs check the loaders themselves).
#[test]
fn hostile_files_exit_with_status_2_naming_the_file_or_field() {
    let urdf = tmp(
        "hostile.urdf",
        "<robot name=\"x\"><link name=\"a\"><inertial><mass value=\"nan\"/></inertial></link>",
    );
    let dh = tmp(
        "hostile-dh.toml",
        "convention = \"standard\"\ngravity = [0, 0, nan]\n",
    );
    let scenario = tmp(
        "hostile-scenario.toml",
        "name = \"h\"\nduration = 1e308\n[model]\nname = \"thesis-arm\"\n[controller]\nkind = \"pd\"\n",
    );
    let states = tmp("hostile-states.json", "{\"q\": [[1e999, 0, 0]]}");
    let kp = tmp(
        "hostile-kp.toml",
        "name = \"h\"\nduration = 1.0\n[model]\nname = \"thesis-arm\"\n[controller]\nkind = \"pd\"\nkp = [1e308, 1e308, 1e308]\n",
    );
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["model", "show", &urdf], "hostile.urdf"),
        (vec!["model", "show", &dh], "hostile-dh.toml"),
        (vec!["run", &scenario], "duration"),
        (vec!["run", &kp], "controller.kp"),
        (
            vec!["dynamics", "--model", "thesis-arm", "--states", &states],
            "hostile-states.json",
        ),
    ];
    for (args, needle) in cases {
        let (code, _, err) = sacm(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
