//! The `payload` key of `summary.json` and the lines `sacm run` prints for it, when the
//! controller's estimate is a payload (`estimate = "payload"` or `"payload-point-mass"`).
//!
//! The value: with a supervisor that returned to adaptive mode, the estimator's estimate it
//! handed to the adaptive law at the last return (the tape's `hat_*` row before that switch:
//! the identification the PD mode ended with; afterwards the adaptive law keeps moving its
//! own copy to track, not to identify); otherwise the final estimate (the last row). Reported
//! in the model's tip frame and exported in each consumer's frame
//! (sacm_core::model::payload_export).

use sacm_core::estimation::{payload_report, PayloadReport};
use sacm_core::sim::{RunOutput, Simulation};
use serde_json::{json, Value};

use crate::CliError;

/// The run's payload estimate: its report, the row's time and what it is; `None` when the
/// controller estimates no payload.
pub struct RunPayload {
    pub report: PayloadReport,
    pub t: f64,
    pub value: &'static str,
}

/// The tape row of the reported estimate (module doc) and what it is.
fn reported_row(out: &RunOutput) -> Option<(usize, &'static str)> {
    let rows = out.tape.len();
    let last = rows.checked_sub(1)?;
    let returned = out.tape.column("mode").and_then(|m| {
        (1..m.len())
            .rev()
            .find(|&k| m[k - 1] == 0.0 && m[k] == 1.0)
            .map(|k| k - 1)
    });
    Some(match returned {
        Some(k) => (
            k,
            "estimate handed to the adaptive law at the last return to adaptive mode",
        ),
        None => (last, "final estimate"),
    })
}

/// The report of the run's payload estimate; `None` when the controller estimates no
/// payload.
pub fn final_payload(sim: &Simulation, out: &RunOutput) -> Result<Option<RunPayload>, CliError> {
    let Some(par) = sim.controller.parameterization() else {
        return Ok(None);
    };
    if par.payload().is_none() {
        return Ok(None);
    }
    let Some((row, value)) = reported_row(out) else {
        return Ok(None);
    };
    let theta: Option<Vec<f64>> = par
        .names()
        .iter()
        .map(|n| {
            out.tape
                .column(&format!("hat_{n}"))
                .and_then(|c| c.get(row).copied())
        })
        .collect();
    let Some(theta) = theta else {
        return Ok(None);
    };
    let t = out
        .tape
        .column("t")
        .and_then(|c| c.get(row).copied())
        .unwrap_or(f64::NAN);
    let report =
        payload_report(par, &sim.plant.model, &theta, None).map_err(|e| CliError::Arg {
            field: "payload report".into(),
            value: e.to_string(),
            expected: "a payload estimate on the model's tip body".into(),
        })?;
    Ok(report.map(|report| RunPayload { report, t, value }))
}

fn matrix(m: &nalgebra::Matrix3<f64>) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

/// The `payload` value of `summary.json`.
pub fn payload_json(p: &RunPayload, out: &RunOutput) -> Value {
    let r = &p.report;
    let e = &r.exports;
    let t = &e.tip;
    json!({
        "estimate": r.kind.name(),
        "value": p.value,
        "t": p.t,
        "body": r.body,
        "frame": e.tip_frame,
        "mass": t.mass,
        "com": [t.com.x, t.com.y, t.com.z],
        "inertia": matrix(&t.inertia_com),
        "consistent": r.consistent,
        "projected": out.counters.consistency_projections,
        "projected_for_report": !r.consistent,
        "identifiable": r.identifiable,
        "not_identifiable": r.not_identifiable,
        "franka": {
            "frame": e.franka_frame,
            "mass": e.franka.load_mass,
            "F_x_Cload": e.franka.f_x_cload,
            "load_inertia": e.franka.load_inertia,
        },
        "ur": {
            "frame": e.ur_frame,
            "mass": e.ur.mass,
            "cog": e.ur.cog,
            "inertia": e.ur.inertia,
        },
        "urdf_frame": e.urdf_frame,
        "urdf": e.urdf,
    })
}

/// What `sacm run` prints of the payload.
pub fn print(p: &RunPayload, out: &RunOutput) {
    let r = &p.report;
    let e = &r.exports;
    let t = &e.tip;
    let v = |x: &[f64]| {
        x.iter()
            .map(|v| format!("{v:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "payload ({}, {} at t = {} s) in frame {}: mass {:.4} kg, com [{}] m, {}; consistency projections during the run: {}",
        r.kind.name(),
        p.value,
        p.t,
        e.tip_frame,
        t.mass,
        v(t.com.as_slice()),
        if r.consistent {
            "consistent".to_string()
        } else {
            "not consistent: projected for the report".to_string()
        },
        out.counters.consistency_projections
    );
    if !r.not_identifiable.is_empty() {
        println!(
            "  not identifiable on this arm (reported as 0): {}",
            r.not_identifiable.join(", ")
        );
    }
    println!(
        "  libfranka setLoad({:.6}, {{{}}}, {{{}}})  // flange frame {}",
        e.franka.load_mass,
        v(&e.franka.f_x_cload),
        v(&e.franka.load_inertia),
        e.franka_frame
    );
    println!(
        "  UR set_payload({:.6}, [{}])  # tool flange frame {}",
        e.ur.mass,
        v(&e.ur.cog),
        e.ur_frame
    );
    print!("{}", e.urdf);
}
