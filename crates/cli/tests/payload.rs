//! `sacm run` with the payload as the estimate: the `payload` key of summary.json (the
//! identified payload in the tip frame and its exports) and the lines printed for it; no
//! `payload` key when the estimate is not a payload.

mod common;

use common::sacm;

use serde_json::Value;

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sacm-payload-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// PD + torque estimator on the Panda (default estimate on a URDF arm: the payload), a
/// 1.5 kg point mass at (0.03, -0.02, 0.17) m in panda_link7 attached at t = 0.
fn scenario() -> String {
    format!(
        r#"name = "panda-payload"
duration = 6.0
[model]
name = "{}/../../models/urdf/panda/panda.urdf"
lock = [{{ joint = "panda_finger_joint1", value = 0.02 }}, {{ joint = "panda_finger_joint2", value = 0.02 }}]
[controller]
kind = "pd"
gravity_compensation = true
[controller.estimator]
[trajectory]
kind = "harmonic"
A = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
B = [0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15]
phi = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
omega = 0.9
multipliers = [[4.0, 3.0], [3.0, 2.0], [2.0, 1.0], [4.0, 3.0], [3.0, 2.0], [2.0, 1.0], [4.0, 3.0]]
[[event]]
kind = "attach"
t = 0.0
name = "box"
mass = 1.5
position = [0.03, -0.02, 0.17]
"#,
        env!("CARGO_MANIFEST_DIR")
    )
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn the_summary_gives_the_payload_and_its_exports() {
    let d = dir("panda");
    let file = d.join("panda-payload.toml");
    std::fs::write(&file, scenario()).unwrap();
    let out_dir = d.join("out");
    let (code, out, err) = sacm(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    let p = &s["payload"];
    assert_eq!(p["estimate"], "payload");
    assert_eq!(p["body"], "panda_link7");
    assert_eq!(p["frame"], "panda_hand_tcp");
    assert_eq!(p["value"], "final estimate");
    assert!(p["consistent"].is_boolean() && p["projected"].is_u64());
    assert_eq!(p["not_identifiable"].as_array().unwrap().len(), 0);
    let m = num(&p["mass"]);
    assert!((m - 1.5).abs() <= 0.02 * 1.5, "mass {m}");
    // libfranka: the centre of mass in the flange frame, 0.107 m below link7's origin along z.
    let f = &p["franka"];
    assert_eq!(f["frame"], "panda_link8");
    let c: Vec<f64> = f["F_x_Cload"].as_array().unwrap().iter().map(num).collect();
    let want = [0.03, -0.02, 0.17 - 0.107];
    let err_c: f64 = c
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(err_c <= 0.01, "F_x_Cload {c:?}");
    let li: Vec<f64> = f["load_inertia"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    assert_eq!(li.len(), 9);
    assert_eq!((li[1], li[2], li[5]), (li[3], li[6], li[7]), "symmetric");
    // The tip frame (panda_hand_tcp: 0.2104 m along z, turned -45 degrees about z) sees the
    // same centre of mass at -0.0404 m along z.
    let com: Vec<f64> = p["com"].as_array().unwrap().iter().map(num).collect();
    assert!((com[2] - (0.17 - 0.2104)).abs() <= 0.01, "com {com:?}");
    assert_eq!(p["ur"]["frame"], "panda_hand_tcp");
    assert_eq!(num(&p["ur"]["mass"]), m);
    let urdf = p["urdf"].as_str().unwrap();
    assert!(
        urdf.contains("<inertial>") && urdf.contains("<mass value=\""),
        "{urdf}"
    );
    assert!(
        out.contains("libfranka setLoad(") && out.contains("UR set_payload("),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_summary_without_a_payload_estimate_has_no_payload_key() {
    let d = dir("builtin");
    let (code, out, err) = sacm(&[
        "run",
        "pd-ls-large",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "duration=0.5",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert!(s.get("payload").is_none());
    assert!(!out.contains("setLoad"));
    let _ = std::fs::remove_dir_all(&d);
}
