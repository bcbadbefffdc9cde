//! The identified payload's exports (sacm_core::model::payload_export) on the committed
//! Panda and UR5 URDFs, against an independent computation: the payload built as point
//! masses at known points of the tip body, each point moved into the consumer's frame by the
//! URDF's own numbers and the mass, centre of mass and inertia summed directly; and the URDF
//! block read back by the project's loader.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};
use sacm_core::model::payload_export::{export_payload, ExportFrames, PayloadInFrame};
use sacm_core::model::{Inertia, Model};
use sacm_io::load_model;
use sacm_io::urdf::{load_urdf_str, UrdfOptions};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn panda() -> Model {
    let locks = [
        ("panda_finger_joint1".to_string(), 0.02),
        ("panda_finger_joint2".to_string(), 0.02),
    ];
    load_model(&repo("models/urdf/panda/panda.urdf"), &locks).unwrap()
}

fn ur5() -> Model {
    load_model(&repo("models/urdf/ur5/ur5.urdf"), &[]).unwrap()
}

/// Point masses (kg, tip body frame, m).
const CLOUD: [(f64, [f64; 3]); 4] = [
    (0.6, [0.03, -0.02, 0.17]),
    (0.4, [-0.05, 0.04, 0.12]),
    (0.3, [0.01, 0.07, 0.21]),
    (0.2, [0.06, 0.0, 0.09]),
];

/// The cloud as the model's inertia (about the body origin).
fn cloud_inertia() -> Inertia {
    CLOUD.iter().fold(Inertia::zero(), |acc, (m, x)| {
        acc.add(&Inertia::point_mass(*m, Vector3::from(*x)))
    })
}

/// Mass, centre of mass and inertia about it of the cloud with every point moved by `to_f`
/// (tip body coordinates to the frame's), summed point by point.
fn cloud_in(to_f: impl Fn(Vector3<f64>) -> Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let pts: Vec<(f64, Vector3<f64>)> = CLOUD
        .iter()
        .map(|(m, x)| (*m, to_f(Vector3::from(*x))))
        .collect();
    let mass: f64 = pts.iter().map(|p| p.0).sum();
    let com = pts.iter().fold(Vector3::zeros(), |a, (m, x)| a + *m * x) / mass;
    let mut i = Matrix3::zeros();
    for (m, x) in &pts {
        let r = x - com;
        i += *m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
    }
    (mass, com, i)
}

/// Round-off of a few dozen operations on numbers of order one (kg, 0.1 m, 0.01 kg m^2).
fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-13, "{what}: {a} vs {b}");
}

#[test]
fn franka_exports_are_the_cloud_seen_from_the_flange() {
    let model = panda();
    let body = model.body_index("panda_link7").unwrap();
    let frames = ExportFrames::defaults(&model, body);
    assert_eq!(model.frames()[frames.franka].name, "panda_link8");
    let e = export_payload(&model, body, &cloud_inertia(), &frames).unwrap();
    assert_eq!(e.franka_frame, "panda_link8");
    // panda_joint8: xyz = "0 0 0.107", rpy = "0 0 0" from panda_link7.
    let (m, c, i) = cloud_in(|x| x - Vector3::new(0.0, 0.0, 0.107));
    close(e.franka.load_mass, m, "mass");
    for k in 0..3 {
        close(e.franka.f_x_cload[k], c[k], "F_x_Cload");
    }
    // Column-major: entry (r, c) at 3 c + r.
    for col in 0..3 {
        for row in 0..3 {
            close(
                e.franka.load_inertia[3 * col + row],
                i[(row, col)],
                "load_inertia",
            );
        }
    }
}

#[test]
// The URDF's own digits (1.57079632679), not pi / 2.
#[allow(clippy::approx_constant)]
fn ur_exports_are_the_cloud_seen_from_tool0_not_ee_link() {
    let model = ur5();
    let body = model.body_index("wrist_3_link").unwrap();
    let frames = ExportFrames::defaults(&model, body);
    assert_eq!(model.frames()[frames.ur].name, "tool0");
    let e = export_payload(&model, body, &cloud_inertia(), &frames).unwrap();
    assert_eq!(e.ur_frame, "tool0");
    // wrist_3_link-tool0_fixed_joint: xyz = "0 0.0823 0", rpy = "-1.57079632679 0 0": a
    // rotation about x, R = [[1, 0, 0], [0, c, -s], [0, s, c]]; x_F = R^T (x_B - p).
    let (s, co) = (-1.57079632679f64).sin_cos();
    let to_tool0 = |x: Vector3<f64>| {
        let d = x - Vector3::new(0.0, 0.0823, 0.0);
        Vector3::new(d.x, co * d.y + s * d.z, -s * d.y + co * d.z)
    };
    let (m, c, i) = cloud_in(to_tool0);
    close(e.ur.mass, m, "mass");
    for k in 0..3 {
        close(e.ur.cog[k], c[k], "cog");
    }
    let want = [
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)],
    ];
    for k in 0..6 {
        close(
            e.ur.inertia[k],
            want[k],
            "inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]",
        );
    }
    // ee_link sits where tool0 does but is turned (rpy "0 0 1.5708" against "-1.5708 0 0"):
    // its cog is another vector, so the frame matters.
    let ee = model.frame_index("ee_link").unwrap();
    let named = ExportFrames { ur: ee, ..frames };
    let other = export_payload(&model, body, &cloud_inertia(), &named).unwrap();
    assert!((Vector3::from(other.ur.cog) - Vector3::from(e.ur.cog)).norm() > 0.05);
}

#[test]
fn the_urdf_block_reads_back_as_the_same_inertia() {
    for (model, body) in [(panda(), "panda_link7"), (ur5(), "wrist_3_link")] {
        let b = model.body_index(body).unwrap();
        let frames = ExportFrames::defaults(&model, b);
        let e = export_payload(&model, b, &cloud_inertia(), &frames).unwrap();
        let urdf = format!(
            r#"<robot name="carrier">
  <link name="base"/>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="carrier"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="1" lower="-1" upper="1" velocity="1"/>
  </joint>
  <link name="carrier">
{}  </link>
</robot>"#,
            e.urdf
        );
        let carrier = load_urdf_str(&urdf, "carrier.urdf", &UrdfOptions::default()).unwrap();
        let read = carrier.inertia(0);
        // The printed numbers round-trip: the loader builds exactly the exported payload.
        let exported = PayloadInFrame {
            mass: e.tip.mass,
            com: e.tip.com,
            inertia_com: e.tip.inertia_com,
        }
        .to_inertia();
        assert_eq!(read.parameters(), exported.parameters(), "{body}");
        // And that is the cloud in the tip frame, by another route: the whole inertia moved
        // from the body frame into the tip frame (X_FB = X_BF^-1).
        let x_bf = model.frames()[model.tip_frame()].placement;
        let want = cloud_inertia().transformed(&x_bf.inverse());
        let (a, w) = (read.parameters(), want.parameters());
        for k in 0..10 {
            close(a[k], w[k], &format!("{body} parameter {k}"));
        }
        assert_eq!(e.urdf_frame, model.frames()[model.tip_frame()].name);
    }
}

#[test]
fn export_frames_must_be_on_the_tip_body() {
    let model = panda();
    let body = model.body_index("panda_link7").unwrap();
    let d = ExportFrames::defaults(&model, body);
    let tip = model.tip_frame();
    assert_eq!((d.ur, d.urdf), (tip, tip), "the Panda has no tool0");
    let named = ExportFrames::named(&model, body, None, Some("panda_hand"), None).unwrap();
    assert_eq!(model.frames()[named.ur].name, "panda_hand");
    for bad in ["panda_link3", "no_such_frame"] {
        let e = ExportFrames::named(&model, body, Some(bad), None, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("payload export frame (franka)")
                && e.contains(bad)
                && e.contains("panda_link7")
                && e.contains("panda_link8"),
            "{e}"
        );
    }
    let u = ur5();
    let wrist = u.body_index("wrist_3_link").unwrap();
    let d = ExportFrames::defaults(&u, wrist);
    assert_eq!(d.franka, u.tip_frame(), "the UR5 has no panda_link8");
}
