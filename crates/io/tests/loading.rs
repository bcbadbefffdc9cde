//! Loading models and states: equivalences, and bad input reported with the field and value.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;
use sacm_core::dynamics::*;
use sacm_core::model::builtin::builtin;
use sacm_io::dh_toml::load_dh_str;
use sacm_io::states::parse_states;
use sacm_io::urdf::{load_urdf_file, load_urdf_str, UrdfOptions};
use sacm_io::{load_model, parse_lock, LoadError};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn puma560_dh_file_equals_the_builtin() {
    let a = load_model(&repo("models/dh/puma560.toml"), &[]).unwrap();
    let b = builtin("puma560").unwrap();
    assert_eq!(a.joint_names(), b.joint_names());
    let (pa, pb) = (a.parameters(), b.parameters());
    for (x, y) in pa.iter().zip(&pb) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
    for (ja, jb) in a.joints().iter().zip(b.joints()) {
        assert!((ja.friction.viscous - jb.friction.viscous).abs() < 1e-12 * jb.friction.viscous);
        assert!((ja.friction.coulomb - jb.friction.coulomb).abs() < 1e-12 * jb.friction.coulomb);
        assert!(jb.armature > 0.0);
        assert!((ja.armature - jb.armature).abs() < 1e-12 * jb.armature);
        assert_eq!(
            ja.limits.lower.map(|v| (v * 1e12).round()),
            jb.limits.lower.map(|v| (v * 1e12).round())
        );
    }
    assert_eq!(
        a.warnings().len(),
        2,
        "the two published inconsistencies are reported"
    );
}

#[test]
fn modified_dh_gives_the_same_arm_as_standard_dh() {
    // A planar 2R arm, link lengths 0.7 and 0.4, written in both conventions.
    let std = r#"
        convention = "standard"
        [[link]]
        dh = [0.0, 0.0, 0.7, 0.0]
        mass = 2.0
        com = [-0.35, 0.0, 0.0]
        inertia = [0.01, 0.08, 0.08, 0.0, 0.0, 0.0]
        [[link]]
        dh = [0.0, 0.0, 0.4, 0.0]
        mass = 1.0
        com = [-0.2, 0.0, 0.0]
        inertia = [0.005, 0.02, 0.02, 0.0, 0.0, 0.0]
    "#;
    let modified = r#"
        convention = "modified"
        tool = { xyz = [0.4, 0.0, 0.0] }
        [[link]]
        dh = [0.0, 0.0, 0.0, 0.0]
        mass = 2.0
        com = [0.35, 0.0, 0.0]
        inertia = [0.01, 0.08, 0.08, 0.0, 0.0, 0.0]
        [[link]]
        dh = [0.0, 0.0, 0.7, 0.0]
        mass = 1.0
        com = [0.2, 0.0, 0.0]
        inertia = [0.005, 0.02, 0.02, 0.0, 0.0, 0.0]
    "#;
    let a = load_dh_str(std, "std.toml").unwrap();
    let b = load_dh_str(modified, "mod.toml").unwrap();
    let (mut wa, mut wb) = (Workspace::new(&a), Workspace::new(&b));
    let (q, qd, qdd) = ([0.3, -1.1], [0.5, 2.0], [-1.0, 0.7]);
    let (mut ta, mut tb) = ([0.0; 2], [0.0; 2]);
    rnea(&a, &mut wa.rnea, &q, &qd, &qdd, &mut ta).unwrap();
    rnea(&b, &mut wb.rnea, &q, &qd, &qdd, &mut tb).unwrap();
    assert!(
        (ta[0] - tb[0]).abs() < 1e-12 && (ta[1] - tb[1]).abs() < 1e-12,
        "{ta:?} vs {tb:?}"
    );
    let pa = sacm_core::dynamics::kinematics::tip_position(&a, &mut wa.kinematics, &q).unwrap();
    let pb = sacm_core::dynamics::kinematics::tip_position(&b, &mut wb.kinematics, &q).unwrap();
    assert!((pa - pb).norm() < 1e-12);
}

#[test]
fn locking_panda_fingers_gives_seven_dof_and_the_same_arm_torques() {
    let path = repo("models/urdf/panda/panda.urdf");
    let full = load_urdf_file(&path, &UrdfOptions::default()).unwrap();
    assert_eq!(full.dof(), 9);
    assert!(full.warnings().iter().any(|w| w.contains("mimic")));
    let locks = vec![
        ("panda_finger_joint1".to_string(), 0.02),
        ("panda_finger_joint2".to_string(), 0.02),
    ];
    let locked = load_urdf_file(
        &path,
        &UrdfOptions {
            locks,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(locked.dof(), 7);
    // Static gravity torques of the arm joints agree when the fingers sit at the lock position.
    let q7 = [0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.6];
    let mut q9 = q7.to_vec();
    q9.extend([0.02, 0.02]);
    let (mut g7, mut g9) = (vec![0.0; 7], vec![0.0; 9]);
    gravity_torque(&locked, &mut Workspace::new(&locked).rnea, &q7, &mut g7).unwrap();
    gravity_torque(&full, &mut Workspace::new(&full).rnea, &q9, &mut g9).unwrap();
    for i in 0..7 {
        assert!(
            (g7[i] - g9[i]).abs() < 1e-12 * g9[i].abs().max(1.0),
            "joint {i}: {} vs {}",
            g7[i],
            g9[i]
        );
    }
    let mut m = DMatrix::zeros(7, 7);
    crba(&locked, &mut Workspace::new(&locked).crba, &q7, &mut m).unwrap();
    assert!(m.cholesky().is_some());
}

fn urdf_err(text: &str) -> String {
    load_urdf_str(text, "bad.urdf", &UrdfOptions::default())
        .unwrap_err()
        .to_string()
}

const LINK_OK: &str = r#"<inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn arm(child_inertial: &str, joint_type: &str) -> String {
    format!(
        r#"<robot name="r"><link name="base"/><link name="a">{child_inertial}</link>
        <joint name="j" type="{joint_type}"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>"#
    )
}

#[test]
fn bad_urdfs_are_clear_errors() {
    assert!(urdf_err("<robot name='r'><link name='a'>").contains("malformed URDF 'bad.urdf'"));
    let e = urdf_err(&arm(LINK_OK, "floating"));
    assert!(
        e.contains("joint 'j'") && e.contains("Floating") && e.contains("supported are"),
        "{e}"
    );
    let e = urdf_err(&arm("", "revolute"));
    assert!(
        e.contains("link 'a'") && e.contains("joint 'j'") && e.contains("no <inertial>"),
        "{e}"
    );
    let neg = LINK_OK.replace(r#"mass value="1.0""#, r#"mass value="-2.5""#);
    let e = urdf_err(&arm(&neg, "revolute"));
    assert!(
        e.contains("'a'") && e.contains("-2.5") && e.contains(">= 0"),
        "{e}"
    );
    let indefinite = LINK_OK.replace(r#"izz="0.01""#, r#"izz="-0.5""#);
    let e = urdf_err(&arm(&indefinite, "revolute"));
    assert!(e.contains("'a'") && e.contains("semi-definite"), "{e}");
    let tri = LINK_OK.replace(r#"izz="0.01""#, r#"izz="0.05""#);
    let e = urdf_err(&arm(&tri, "revolute"));
    assert!(e.contains("triangle"), "{e}");
    let ok = load_urdf_str(
        &arm(&tri, "revolute"),
        "x",
        &UrdfOptions {
            allow_triangle_violations: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(ok.warnings().len(), 1);
    let two_roots = r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#;
    assert!(urdf_err(two_roots).contains("exactly one root"));
    let e = load_urdf_str(
        &arm(LINK_OK, "revolute"),
        "x",
        &UrdfOptions {
            locks: vec![("nope".into(), 0.0)],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("nope") && e.to_string().contains("a joint of"),
        "{e}"
    );
    let e = load_urdf_str(
        &arm(LINK_OK, "revolute"),
        "x",
        &UrdfOptions {
            locks: vec![("j".into(), 3.0)],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("within the joint's limits"), "{e}");
    let e = load_model("/no/such/file.urdf", &[]).unwrap_err();
    assert!(matches!(e, LoadError::Io { .. }));
    let e = load_model("no-such-arm", &[]).unwrap_err().to_string();
    assert!(e.contains("no-such-arm") && e.contains("thesis-arm"), "{e}");
    assert!(parse_lock("j")
        .unwrap_err()
        .to_string()
        .contains("JOINT=VALUE"));
    assert!(parse_lock("j=abc").unwrap_err().to_string().contains("abc"));
}

#[test]
fn bad_dh_tables_are_clear_errors() {
    let row = |dh: &str| {
        format!("convention = \"standard\"\n[[link]]\ndh = {dh}\nmass = 1.0\ninertia = [0.1, 0.1, 0.1, 0, 0, 0]\n")
    };
    let e = load_dh_str(&row("[0.0, 0.0, 1.0]"), "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link[0].dh") && e.contains("3 numbers") && e.contains("expected 4 numbers"),
        "{e}"
    );
    let e = load_dh_str(&(row("[0, 0, 1, 0]") + "colour = 3\n"), "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("colour") && e.contains("line"),
        "unknown key with its line: {e}"
    );
    let e = load_dh_str(
        "convention = \"sideways\"\n[[link]]\ndh = [0,0,0,0]\n",
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("convention") && e.contains("sideways"), "{e}");
    let e = load_dh_str(
        &row("[0, 0, 1, 0]").replace("mass = 1.0", "mass = -1.0"),
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link[0].mass") && e.contains("-1"), "{e}");
    let e = load_dh_str(
        &row("[0, 0, 1, 0]").replace("[0.1, 0.1, 0.1, 0, 0, 0]", "[0.1, 0.1]"),
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link[0].inertia"), "{e}");
    let e = load_dh_str(
        &row("[0, 0, 1, 0]").replace("mass = 1.0", "mass = \"heavy\""),
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("mass") && e.contains("line"), "{e}");
}

#[test]
fn bad_state_files_are_clear_errors() {
    let e = parse_states(
        r#"{"q": [[0, 0]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]]}"#,
        "s.json",
        3,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("q[0]") && e.contains("2 numbers") && e.contains("3 numbers"),
        "{e}"
    );
    let e = parse_states(
        r#"{"q": [[0, 0, 0]], "qd": [], "qdd": [[0, 0, 0]]}"#,
        "s.json",
        3,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("qd") && e.contains("0 rows"), "{e}");
    let e = parse_states(
        r#"{"q": [[0, NaN, 0]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]]}"#,
        "s.json",
        3,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("s.json") && e.contains("line 1"),
        "NaN is not JSON: {e}"
    );
    let e = parse_states(
        r#"{"q": [[0, 1e999, 0]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]]}"#,
        "s.json",
        3,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("s.json"), "{e}");
    let e = parse_states(
        r#"{"q": [[0, 0, 0]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]], "extra": 1}"#,
        "s.json",
        3,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("extra"), "{e}");
    let ok = parse_states(
        r#"{"q": [[0, 0, 0]], "qd": [[0, 0, 0]], "qdd": [[0, 0, 0]], "tau": [[1, 2, 3]]}"#,
        "s.json",
        3,
    )
    .unwrap();
    assert_eq!(ok.tau.unwrap()[0], vec![1.0, 2.0, 3.0]);
}

/// Built-ins and a URDF written out by `urdf_write::model_urdf` load back to the same
/// rigid-body dynamics: RNEA at seeded random states to 1e-9 relative (the placements' rpy
/// round trip and the shortest round-trip numbers; URDF carries no armature), the same joints
/// and friction.
#[test]
fn a_model_written_as_urdf_loads_back_to_the_same_dynamics() {
    use sacm_core::dynamics::{rnea, Workspace};
    for name in ["thesis-arm", "puma560", "models/urdf/panda/panda.urdf"] {
        let path = if name.ends_with(".urdf") {
            format!("{}/../../{name}", env!("CARGO_MANIFEST_DIR"))
        } else {
            name.to_string()
        };
        let m = sacm_io::load_model(&path, &[]).unwrap();
        let text = sacm_io::urdf_write::model_urdf(&m, &Default::default());
        // (The thesis arm's links are rods: zero moments about their axis, at the limit of the
        // triangle inequality the loader checks by default.)
        let opts = sacm_io::urdf::UrdfOptions {
            allow_triangle_violations: true,
            ..Default::default()
        };
        let back = sacm_io::urdf::load_urdf_str(&text, "written", &opts).unwrap();
        assert_eq!(back.dof(), m.dof(), "{name}");
        for (a, b) in m.joints().iter().zip(back.joints()) {
            assert_eq!(
                (a.name.as_str(), a.kind.is_prismatic()),
                (b.name.as_str(), b.kind.is_prismatic())
            );
            assert_eq!(a.friction, b.friction, "{name}: {}", a.name);
        }
        let (mut wa, mut wb) = (Workspace::new(&m), Workspace::new(&back));
        let states = sacm_core::dynamics::base_parameters::random_states(&m, 20, 7);
        let n = m.dof();
        let (mut ta, mut tb) = (vec![0.0; n], vec![0.0; n]);
        for (q, qd, qdd) in &states {
            rnea(&m, &mut wa.rnea, q, qd, qdd, &mut ta).unwrap();
            rnea(&back, &mut wb.rnea, q, qd, qdd, &mut tb).unwrap();
            // URDF has no armature: the original's share comes off.
            for i in 0..n {
                ta[i] -= m.armature()[i] * qdd[i];
            }
            let scale = ta.iter().map(|v| v.abs()).fold(1.0, f64::max);
            for i in 0..n {
                assert!(
                    (ta[i] - tb[i]).abs() <= 1e-9 * scale,
                    "{name}: joint {i}: {} vs {}",
                    ta[i],
                    tb[i]
                );
            }
        }
    }
}
