//! `sacm bench dynamics`: ns per call, Pinocchio's method (median over repetitions of one
//! timed pass over N random states).

use std::hint::black_box;
use std::time::Instant;

use clap::Args;
use nalgebra::DMatrix;
use sacm_core::dynamics::base_parameters::random_states;
use sacm_core::dynamics::*;

use crate::{load, CliError};

#[derive(Args)]
pub struct BenchArgs {
    /// A built-in name, a .urdf file or a DH .toml file.
    #[arg(long, default_value = "thesis-arm")]
    pub model: String,
    /// Lock a URDF joint at a position: JOINT=VALUE (repeatable).
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
    /// Random states per pass.
    #[arg(long, default_value_t = 1000)]
    pub states: usize,
    /// Timed passes; the median is reported.
    #[arg(long, default_value_t = 21)]
    pub reps: usize,
}

fn median_ns(reps: usize, n_states: usize, mut pass: impl FnMut()) -> f64 {
    pass(); // warm up
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            pass();
            s.elapsed().as_nanos() as f64 / n_states as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    if a.states == 0 || a.reps == 0 {
        return Err(CliError::Arg {
            field: "--states / --reps".into(),
            value: format!("{} / {}", a.states, a.reps),
            expected: "positive counts".into(),
        });
    }
    let model = load(&a.model, &a.locks)?;
    let n = model.dof();
    let states = random_states(&model, a.states, 42);
    let mut ws = Workspace::new(&model);
    let mut tau = vec![0.0; n];
    let mut out = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let mut y = DMatrix::zeros(n, 10 * n);
    let mut jac = DMatrix::zeros(6, n);
    let tip = model.tip_frame();
    let r = a.reps;
    let ns = a.states;
    let rnea_ns = median_ns(r, ns, || {
        for (q, qd, qdd) in &states {
            rnea(&model, &mut ws.rnea, q, qd, qdd, &mut tau).unwrap();
            black_box(&tau);
        }
    });
    println!("rnea {rnea_ns:.1} ns");
    let crba_ns = median_ns(r, ns, || {
        for (q, _, _) in &states {
            crba(&model, &mut ws.crba, q, &mut m).unwrap();
            black_box(&m);
        }
    });
    println!("crba {crba_ns:.1} ns");
    // Forward dynamics at the torque of each state's own acceleration.
    let taus: Vec<Vec<f64>> = states
        .iter()
        .map(|(q, qd, qdd)| {
            let mut t = vec![0.0; n];
            rnea(&model, &mut ws.rnea, q, qd, qdd, &mut t).unwrap();
            t
        })
        .collect();
    let aba_ns = median_ns(r, ns, || {
        for ((q, qd, _), t) in states.iter().zip(&taus) {
            aba(&model, &mut ws.aba, q, qd, t, &mut out).unwrap();
            black_box(&out);
        }
    });
    println!("aba {aba_ns:.1} ns");
    let reg_ns = median_ns(r, ns, || {
        for (q, qd, qdd) in &states {
            joint_torque_regressor(&model, &mut ws.regressor, q, qd, qdd, &mut y).unwrap();
            black_box(&y);
        }
    });
    println!("regressor {reg_ns:.1} ns");
    let fk_ns = median_ns(r, ns, || {
        for (q, _, _) in &states {
            forward_kinematics(&model, &mut ws.kinematics, q).unwrap();
            black_box(&ws.kinematics.o);
        }
    });
    println!("fk {fk_ns:.1} ns");
    let jac_ns = median_ns(r, ns, || {
        for (q, _, _) in &states {
            forward_kinematics(&model, &mut ws.kinematics, q).unwrap();
            frame_jacobian(&model, &ws.kinematics, tip, &mut jac).unwrap();
            black_box(&jac);
        }
    });
    println!("jacobian {jac_ns:.1} ns");
    Ok(())
}
