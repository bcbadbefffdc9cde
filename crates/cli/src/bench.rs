//! `sacm bench dynamics`: ns per call, Pinocchio's method (median over repetitions of one
//! timed pass over N random states).

use std::hint::black_box;
use std::time::Instant;

use clap::Args;
use nalgebra::DMatrix;
use sacm_core::dynamics::base_parameters::random_states;
use sacm_core::dynamics::generated::GeneratedForward;
use sacm_core::dynamics::*;
use sacm_core::model::Model;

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
    /// Also time the batched calls (`rnea-batch`, `aba-batch`, `regressor-batch`: ns per
    /// state) on batches of this many random states.
    #[arg(long)]
    pub batch: Option<usize>,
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
    // The generic recursions first; the generated kernels of the structure, if any, after.
    let with_kernels = load(&a.model, &a.locks)?;
    let mut model = with_kernels.clone();
    model.set_generated_kernels(false);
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
    outln!("rnea {rnea_ns:.1} ns");
    let crba_ns = median_ns(r, ns, || {
        for (q, _, _) in &states {
            crba(&model, &mut ws.crba, q, &mut m).unwrap();
            black_box(&m);
        }
    });
    outln!("crba {crba_ns:.1} ns");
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
    outln!("aba {aba_ns:.1} ns");
    let reg_ns = median_ns(r, ns, || {
        for (q, qd, qdd) in &states {
            joint_torque_regressor(&model, &mut ws.regressor, q, qd, qdd, &mut y).unwrap();
            black_box(&y);
        }
    });
    outln!("regressor {reg_ns:.1} ns");
    let fk_ns = median_ns(r, ns, || {
        for (q, _, _) in &states {
            forward_kinematics(&model, &mut ws.kinematics, q).unwrap();
            black_box(&ws.kinematics.o);
        }
    });
    outln!("fk {fk_ns:.1} ns");
    let jac_ns = median_ns(r, ns, || {
        for (q, _, _) in &states {
            forward_kinematics(&model, &mut ws.kinematics, q).unwrap();
            frame_jacobian(&model, &ws.kinematics, tip, &mut jac).unwrap();
            black_box(&jac);
        }
    });
    outln!("jacobian {jac_ns:.1} ns");
    if let Some(b) = a.batch {
        bench_batch(&model, b, r)?;
    }
    if let Some(name) = with_kernels.generated_kernel() {
        let model = &with_kernels;
        let kernel = if model.generated_symmetric_variant() {
            format!("{name}, variant for symmetric bodies")
        } else {
            name.to_string()
        };
        let ns_rnea = median_ns(r, ns, || {
            for (q, qd, qdd) in &states {
                rnea(model, &mut ws.rnea, q, qd, qdd, &mut tau).unwrap();
                black_box(&tau);
            }
        });
        outln!("rnea-generated {ns_rnea:.1} ns (kernel {kernel})");
        // Both traced forward dynamics, the default (CRBA) first.
        for method in [GeneratedForward::Crba, GeneratedForward::Aba] {
            let mut m = model.clone();
            m.set_generated_forward(method);
            let ns_fd = median_ns(r, ns, || {
                for ((q, qd, _), t) in states.iter().zip(&taus) {
                    aba(&m, &mut ws.aba, q, qd, t, &mut out).unwrap();
                    black_box(&out);
                }
            });
            outln!(
                "fd-generated-{} {ns_fd:.1} ns (kernel {kernel})",
                method.name()
            );
        }
        let ns_fk = median_ns(r, ns, || {
            for (q, _, _) in &states {
                forward_kinematics(model, &mut ws.kinematics, q).unwrap();
                black_box(&ws.kinematics.o);
            }
        });
        outln!("fk-generated {ns_fk:.1} ns (kernel {kernel})");
    }
    Ok(())
}

/// The batched calls on `count` random states: ns per state.
fn bench_batch(model: &Model, count: usize, reps: usize) -> Result<(), CliError> {
    if count == 0 {
        return Err(CliError::Arg {
            field: "--batch".into(),
            value: "0".into(),
            expected: "a positive number of states".into(),
        });
    }
    let n = model.dof();
    let states = random_states(model, count, 43);
    let flat = |k: usize| -> Vec<f64> {
        states
            .iter()
            .flat_map(|s| match k {
                0 => s.0.clone(),
                1 => s.1.clone(),
                _ => s.2.clone(),
            })
            .collect()
    };
    let (q, qd, qdd) = (flat(0), flat(1), flat(2));
    let mut ws = BatchWs::new(model);
    let mut tau = vec![0.0; count * n];
    let mut out = vec![0.0; count * n];
    let mut y = vec![0.0; count * n * 10 * n];
    let t = median_ns(reps, count, || {
        rnea_batch(model, &mut ws, &q, &qd, &qdd, &mut tau).unwrap();
        black_box(&tau);
    });
    outln!("rnea-batch {t:.1} ns (per state, {count} states)");
    let t = median_ns(reps, count, || {
        aba_batch(model, &mut ws, &q, &qd, &tau, &mut out).unwrap();
        black_box(&out);
    });
    outln!("aba-batch {t:.1} ns (per state, {count} states)");
    let t = median_ns(reps, count, || {
        regressor_batch(model, &mut ws, &q, &qd, &qdd, &mut y).unwrap();
        black_box(&y);
    });
    outln!("regressor-batch {t:.1} ns (per state, {count} states)");
    Ok(())
}

/// `sacm bench control`.
#[derive(Args)]
pub struct ControlBenchArgs {
    /// Models (built-in, .urdf or DH .toml); default: the thesis arm (last body estimated)
    /// and the 7-dof Panda with locked fingers (every body estimated).
    #[arg(long = "model")]
    pub models: Vec<String>,
    /// Lock a URDF joint at a position: JOINT=VALUE (repeatable, for every --model).
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
    /// "last-body" or "all" (default: last-body for the thesis arm, all otherwise).
    #[arg(long)]
    pub estimate: Option<String>,
    /// Only the cases whose name contains this.
    #[arg(long)]
    pub only: Option<String>,
    /// States per pass.
    #[arg(long, default_value_t = 1000)]
    pub states: usize,
    /// Timed passes; the median is reported.
    #[arg(long, default_value_t = 21)]
    pub reps: usize,
}

const PANDA: &str = "models/urdf/panda/panda.urdf";

pub fn run_control(a: &ControlBenchArgs) -> Result<(), CliError> {
    use sacm_core::control::{Measurement, Reference};
    use sacm_core::estimation::Unknowns;
    if a.states == 0 || a.reps == 0 {
        return Err(CliError::Arg {
            field: "--states / --reps".into(),
            value: format!("{} / {}", a.states, a.reps),
            expected: "positive counts".into(),
        });
    }
    let targets: Vec<(String, Vec<String>)> = if a.models.is_empty() {
        let mut t = vec![("thesis-arm".to_string(), vec![])];
        if std::path::Path::new(PANDA).exists() {
            t.push((
                PANDA.to_string(),
                vec![
                    "panda_finger_joint1=0.02".to_string(),
                    "panda_finger_joint2=0.02".to_string(),
                ],
            ));
        }
        t
    } else {
        a.models
            .iter()
            .map(|m| (m.clone(), a.locks.clone()))
            .collect()
    };
    for (name, locks) in targets {
        let model = load(&name, &locks)?;
        let n = model.dof();
        let estimate = a.estimate.clone().unwrap_or_else(|| {
            if name.starts_with("thesis-arm") {
                "last-body".into()
            } else {
                "all".into()
            }
        });
        let unknowns = match estimate.as_str() {
            "last-body" => Unknowns::LastBody,
            "all" => Unknowns::AllBodies,
            other => {
                return Err(CliError::Arg {
                    field: "--estimate".into(),
                    value: other.into(),
                    expected: "last-body or all".into(),
                })
            }
        };
        let label = std::path::Path::new(&name)
            .file_stem()
            .map_or(name.clone(), |s| s.to_string_lossy().into_owned());
        let label = if n == 7 && label == "panda" {
            "panda-7dof".to_string()
        } else {
            label
        };
        // A smooth path of states (estimators see consecutive samples), with the
        // accelerations as measurements and a reference nearby.
        let states = random_states(&model, a.states, 7);
        let mut cases =
            sacm_io::control_bench::cases(&model, &unknowns).map_err(|e| CliError::Arg {
                field: "controller".into(),
                value: e.to_string(),
                expected: "a benchable model".into(),
            })?;
        let mut tau = vec![0.0; n];
        let applied = vec![0.0; n];
        let zeros = vec![0.0; n];
        let p = cases.len();
        for (case_name, case) in cases.iter_mut() {
            if a.only
                .as_ref()
                .is_some_and(|o| !case_name.contains(o.as_str()))
            {
                continue;
            }
            let ns = median_ns(a.reps, a.states, || {
                for (q, qd, qdd) in &states {
                    let y = Measurement {
                        q,
                        qd,
                        qdd: Some(qdd),
                        tau: Some(&applied),
                    };
                    let r = Reference { q, qd: &zeros, qdd };
                    case.step(&y, &r, &mut tau).unwrap();
                    black_box(&tau);
                }
            });
            outln!("{label} {case_name} {ns:.1} ns");
        }
        let _ = p;
    }
    Ok(())
}
