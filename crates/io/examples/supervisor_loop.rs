//! The switching supervisor in a plain loop of the host's own, with no scenario file: the
//! committed Panda URDF (fingers locked), the supervisor built from the core's default
//! configuration (every gain derived from the arm and the control rate, docs/DEFAULTS.md)
//! plus two overrides: `start = adaptive` (the a priori model is the arm's own, so there is
//! nothing to identify first, and the detector is armed long before the change) and gravity
//! compensation in the PD mode. Stepped through `control::Periodic` (the fixed-period
//! contract checked) for 16 s against the core's plant (RK4 at the control period, ideal
//! sensors), a 1.5 kg payload attached to the flange at t = 4 s. Prints the derived gains,
//! the detection delay, the return to adaptive mode and the estimated payload mass (on a
//! URDF arm the default estimate is the payload on the tip body itself, `payload.m`); exits 1
//! if the payload is not detected, 2 on an error. sacm-io is used for the URDF only.
//!
//! Measured (2026-12-17): detected after 9 ms; back in adaptive mode at t = 11.26 s; the
//! estimate of the payload 1.500 kg at 16 s. (With the hand-written gains it replaced,
//! lambda = 10 rad/s and a 20 rad/s PD, the arm never returned to adaptive within 10 s.)
//!
//!     cargo run --release --example supervisor_loop

use std::process::ExitCode;

use nalgebra::Vector3;
use sacm_core::config::{build_supervisor, BuildContext, SupervisorSpec};
use sacm_core::control::{Controller, Measurement, Mode, Periodic, Reference};
use sacm_core::model::Payload;
use sacm_core::sim::integrator::Rk4;
use sacm_core::sim::plant::Plant;
use sacm_core::sim::trajectory::{Harmonic, Trajectory};

const PERIOD: f64 = 1e-3; // s, control and integration step
const DURATION: f64 = 16.0; // s
const ATTACH_AT: f64 = 4.0; // s
const PAYLOAD_KG: f64 = 1.5;

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn main() -> ExitCode {
    match run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("supervisor_loop: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<bool, Box<dyn std::error::Error>> {
    let locks = [
        ("panda_finger_joint1".to_string(), 0.02),
        ("panda_finger_joint2".to_string(), 0.02),
    ];
    let arm = sacm_io::load_model(&repo("models/urdf/panda/panda.urdf"), &locks)?;
    let n = arm.dof();

    // A harmonic path around the Panda's ready pose.
    let ready = vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let k = [[4.0, 3.0], [3.0, 2.0], [2.0, 1.0]];
    let mut path = Harmonic::new(
        ready,
        vec![0.15; n],
        (0..n).map(|i| 0.5 * i as f64).collect(),
        0.9,
        (0..n).map(|i| k[i % 3]).collect(),
    )?;
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(0.0, &mut qr, &mut qdr, &mut qddr)?;

    // The default configuration: PD gains, servo bandwidth, adaptation and estimator gains
    // are derived from the arm and the control rate (sacm_core::config::derive,
    // docs/DEFAULTS.md). The overrides: start in adaptive mode, gravity compensation in PD.
    let mut spec = SupervisorSpec {
        start: Mode::Adaptive,
        ..Default::default()
    };
    spec.pd.gravity_compensation = true;
    let ctx = BuildContext {
        period: PERIOD,
        q0: &qr,
        acceleration_measured: true,
        path: &[],
    };
    // Periodic checks the step contract: one step per period (a missed deadline is an error).
    let mut sup = Periodic::new(build_supervisor(&arm, &mut spec, &ctx)?, PERIOD)?;
    let round = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "derived PD gains: kp = [{}] N m/rad, kv = [{}] N m s/rad",
        round(&spec.pd.kp),
        round(&spec.pd.kv)
    );
    println!(
        "derived gains: estimator gamma0 = {:?}, adaptive gamma = {:?}",
        spec.estimator.gamma0, spec.adaptive.gamma
    );
    println!(
        "derived servo bandwidth: lambda = [{}] rad/s",
        round(&spec.adaptive.lambda)
    );
    let mass_index = sup
        .inner()
        .estimator()
        .parameterization()
        .names()
        .iter()
        .position(|s| s == "payload.m")
        .ok_or("the estimate has no payload.m")?;

    // The loop: the plant starts on the path, the supervisor in adaptive mode.
    let mut plant = Plant::new(arm.clone());
    let mut rk4 = Rk4::new(2 * n);
    let mut x: Vec<f64> = qr.iter().chain(&qdr).cloned().collect();
    let (mut qdd, mut tau, mut applied) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let steps = (DURATION / PERIOD).round() as usize;
    let (mut attached, mut detected_at, mut back_at) = (false, None, None);
    for step in 0..steps {
        let t = step as f64 * PERIOD;
        if !attached && t >= ATTACH_AT {
            let flange = Vector3::new(0.0, 0.0, 0.107);
            plant.model.attach_payload(Payload::point_mass(
                "payload",
                n - 1,
                PAYLOAD_KG,
                flange,
            ))?;
            attached = true;
        }
        path.eval(t, &mut qr, &mut qdr, &mut qddr)?;
        let (q, qd) = x.split_at(n);
        plant.acceleration(q, qd, &mut qdd)?;
        let y = Measurement {
            q,
            qd,
            qdd: Some(&qdd),
            tau: (step > 0).then_some(&applied[..]),
        };
        let r = Reference {
            q: &qr,
            qd: &qdr,
            qdd: &qddr,
        };
        sup.step(t, &y, &r, &mut tau)?;
        applied.copy_from_slice(&tau);
        plant.tau.copy_from_slice(&tau);
        rk4.step(&mut plant, t, &mut x, PERIOD)?;
        match sup.inner().mode() {
            Mode::Pd if attached && detected_at.is_none() => detected_at = Some(t),
            Mode::Adaptive if detected_at.is_some() && back_at.is_none() => back_at = Some(t),
            _ => {}
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(format!("the state diverged at t = {t} s").into());
        }
    }
    // On a URDF arm the estimate is the payload on the tip body itself (estimate = "auto").
    let estimate = sup.inner().estimator().estimate()[mass_index];
    println!("payload {PAYLOAD_KG} kg attached at t = {ATTACH_AT} s");
    match detected_at {
        Some(t) => println!("detected after {:.0} ms", 1e3 * (t - ATTACH_AT)),
        None => println!("not detected"),
    }
    match back_at {
        Some(t) => println!("back in adaptive mode at t = {t:.2} s"),
        None => println!("not back in adaptive mode by t = {DURATION} s"),
    }
    println!("estimated payload mass {estimate:.3} kg (the estimator's payload.m)");
    Ok(detected_at.is_some())
}
