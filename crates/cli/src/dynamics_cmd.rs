//! `sacm dynamics`: every dynamics quantity at the states of a JSON file.

use clap::Args;
use nalgebra::DMatrix;
use sacm_core::dynamics::*;
use serde_json::{json, Value};

use crate::{load, CliError};

#[derive(Args)]
pub struct DynamicsArgs {
    /// A built-in name, a .urdf file or a DH .toml file.
    #[arg(long, default_value = "thesis-arm")]
    pub model: String,
    /// Lock a URDF joint at a position: JOINT=VALUE (repeatable).
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
    /// States: {"q": [[..]], "qd": [[..]], "qdd": [[..]], "tau": [[..]] (optional)}.
    #[arg(long)]
    pub states: String,
    /// Output file (default: standard output).
    #[arg(long)]
    pub output: Option<String>,
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::from(
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
    )
}

pub fn run(a: &DynamicsArgs) -> Result<(), CliError> {
    let model = load(&a.model, &a.locks)?;
    let text = std::fs::read_to_string(&a.states).map_err(|e| sacm_io::LoadError::Io {
        path: a.states.clone(),
        source: e,
    })?;
    let states = sacm_io::states::parse_states(&text, &a.states, model.dof())?;
    let n = model.dof();
    let mut ws = Workspace::new(&model);
    let (mut m, mut c, mut y) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, 10 * n),
    );
    let mut out = Vec::with_capacity(states.len());
    for k in 0..states.len() {
        let (q, qd, qdd) = (&states.q[k], &states.qd[k], &states.qdd[k]);
        let (mut tau, mut g, mut nle) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        rnea(&model, &mut ws.rnea, q, qd, qdd, &mut tau)?;
        gravity_torque(&model, &mut ws.rnea, q, &mut g)?;
        nonlinear_effects(&model, &mut ws.rnea, q, qd, &mut nle)?;
        crba(&model, &mut ws.crba, q, &mut m)?;
        coriolis_matrix(&model, &mut ws.coriolis, q, qd, &mut c)?;
        joint_torque_regressor(&model, &mut ws.regressor, q, qd, qdd, &mut y)?;
        let ke = kinetic_energy(&model, &mut ws.rnea, q, qd)?;
        let pe = potential_energy(&model, &mut ws.kinematics, q)?;
        let mut s = json!({
            "tau": tau, "mass_matrix": rows(&m), "gravity": g, "nonlinear_effects": nle,
            "coriolis_matrix": rows(&c), "regressor": rows(&y),
            "kinetic_energy": ke, "potential_energy": pe,
        });
        if let Some(t) = &states.tau {
            let mut qdd_f = vec![0.0; n];
            aba(&model, &mut ws.aba, q, qd, &t[k], &mut qdd_f).map_err(|e| CliError::Arg {
                field: format!("state {k}"),
                value: e.to_string(),
                expected: "a configuration with a positive definite mass matrix".into(),
            })?;
            s["qdd_forward"] = json!(qdd_f);
        }
        out.push(s);
    }
    let doc = json!({
        "model": {"name": model.name(), "joints": model.joint_names(), "dof": n, "parameters": model.parameters()},
        "states": out,
    });
    let text = serde_json::to_string_pretty(&doc).expect("JSON of finite numbers");
    match &a.output {
        Some(p) => std::fs::write(p, text + "\n").map_err(|e| CliError::Write {
            path: p.clone(),
            source: e,
        })?,
        None => outln!("{text}"),
    }
    Ok(())
}
