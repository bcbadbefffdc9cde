//! `sacm model show` and `sacm model list`.

use clap::Args;
use sacm_core::dynamics::base_parameters::{BaseParameters, DEFAULT_TOLERANCE};
use sacm_core::model::builtin::BUILTINS;
use sacm_core::model::{BASE, PARAMS_PER_BODY};

use crate::{load, CliError};

#[derive(Args)]
pub struct ShowArgs {
    /// A built-in name (see `sacm model list`), a .urdf file or a DH .toml file.
    #[arg(default_value = "thesis-arm")]
    pub model: String,
    /// Lock a URDF joint at a position: JOINT=VALUE (repeatable).
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
}

pub fn list() {
    for (name, what) in BUILTINS {
        outln!("{name:<18} {what}");
    }
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into())
}

pub fn show(a: &ShowArgs) -> Result<(), CliError> {
    let model = load(&a.model, &a.locks)?;
    let n = model.dof();
    let g = model.gravity();
    outln!(
        "model {}  ({} dof, gravity [{}, {}, {}] m/s^2)",
        model.name(),
        n,
        g.x,
        g.y,
        g.z
    );
    match model.generated_kernel() {
        Some(k) => outln!(
            "generated dynamics kernels: {k}{} (forward dynamics traced as the {})",
            if model.generated_symmetric_variant() {
                ", variant for bodies symmetric about their x-y plane"
            } else {
                ""
            },
            model.generated_forward().name().to_uppercase()
        ),
        None => {
            outln!("generated dynamics kernels: none for this structure (generic recursions)")
        }
    }
    outln!();
    outln!("joints (the order of q, tau and of every matrix):");
    outln!(
        "  {:>2}  {:<24} {:<10} {:<20} {:<24} {:>9} {:>9}",
        "#",
        "joint",
        "type",
        "parent",
        "axis (joint frame)",
        "lower",
        "upper"
    );
    for (i, j) in model.joints().iter().enumerate() {
        let parent = if j.parent == BASE {
            "base".to_string()
        } else {
            model.joints()[j.parent].body.clone()
        };
        let axis = format!("[{:.3}, {:.3}, {:.3}]", j.axis.x, j.axis.y, j.axis.z);
        outln!(
            "  {:>2}  {:<24} {:<10} {:<20} {:<24} {:>9} {:>9}",
            i,
            j.name,
            j.kind.name(),
            parent,
            axis,
            fmt_opt(j.limits.lower),
            fmt_opt(j.limits.upper)
        );
    }
    outln!();
    outln!("bodies (inertial parameters in the body = joint frame):");
    outln!(
        "  {:>2}  {:<24} {:>10} {:>28} {:>10} {:>10}",
        "#",
        "body",
        "mass kg",
        "centre of mass m",
        "viscous",
        "coulomb"
    );
    let mut total = 0.0;
    for (i, j) in model.joints().iter().enumerate() {
        let inertia = model.inertia(i);
        total += inertia.mass;
        let c = inertia.com();
        outln!(
            "  {:>2}  {:<24} {:>10.4} {:>28} {:>10.4} {:>10.4}",
            i,
            j.body,
            inertia.mass,
            format!("[{:.4}, {:.4}, {:.4}]", c.x, c.y, c.z),
            j.friction.viscous,
            j.friction.coulomb
        );
    }
    outln!("  total moving mass {total:.4} kg");
    let tip = &model.frames()[model.tip_frame()];
    let tip_body = if tip.body == BASE {
        "base".to_string()
    } else {
        model.joints()[tip.body].body.clone()
    };
    outln!(
        "  tip frame '{}' on {} at [{:.4}, {:.4}, {:.4}]",
        tip.name,
        tip_body,
        tip.placement.trans.x,
        tip.placement.trans.y,
        tip.placement.trans.z
    );
    outln!();
    let all = BaseParameters::compute(&model, None, 20 * n + 40, 1, DEFAULT_TOLERANCE)?;
    let last: Vec<usize> = ((n - 1) * PARAMS_PER_BODY..n * PARAMS_PER_BODY).collect();
    let base_last =
        BaseParameters::compute(&model, Some(&last), 20 * n + 40, 1, DEFAULT_TOLERANCE)?;
    outln!("inertial parameters: {} ({} per body: m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)", model.n_parameters(), PARAMS_PER_BODY);
    outln!("base parameters, every body unknown: {}", all.count());
    outln!(
        "base parameters, only the last body ('{}') unknown: {}",
        model.joints()[n - 1].body,
        base_last.count()
    );
    // The names an adaptive law or estimator uses for its estimate (and its bounds).
    use sacm_core::estimation::{FrictionColumns, Parameterization, Unknowns};
    for (label, unknowns) in [
        ("\"last-body\"", Unknowns::LastBody),
        ("\"all\"", Unknowns::AllBodies),
        ("\"payload\"", Unknowns::Payload),
    ] {
        let par = match Parameterization::new(&model, &unknowns, FrictionColumns::default()) {
            Ok(p) => p,
            Err(e) if unknowns == Unknowns::Payload => {
                outln!("estimate = {label}: not available ({e})");
                continue;
            }
            Err(e) => {
                return Err(CliError::Arg {
                    field: "model".into(),
                    value: e.to_string(),
                    expected: "a model whose base parameters can be computed".into(),
                })
            }
        };
        outln!("estimate = {label}: theta =");
        for i in 0..par.rigid_count() {
            outln!("  {:<16} = {}", par.names()[i], par.combination(&model, i));
        }
    }
    for w in model.warnings() {
        outln!("warning: {w}");
    }
    Ok(())
}

#[derive(Args)]
pub struct StructureArgs {
    /// A built-in name (see `sacm model list`), a .urdf file or a DH .toml file.
    #[arg(default_value = "thesis-arm")]
    pub model: String,
    /// Lock a URDF joint at a position: JOINT=VALUE (repeatable).
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
}

/// The model's kinematic structure as JSON (joints with parent, kind, axis and placement;
/// gravity): the input of `scripts/codegen_dynamics.py`, which writes the dynamics kernels for
/// models of that structure. Rotations are row-major; every number is printed exactly
/// (shortest round-trip form).
pub fn structure(a: &StructureArgs) -> Result<(), CliError> {
    let model = load(&a.model, &a.locks)?;
    let g = model.gravity();
    let joints: Vec<serde_json::Value> = model
        .joints()
        .iter()
        .map(|j| {
            let r = &j.placement.rot;
            serde_json::json!({
                "name": j.name,
                "kind": j.kind.name(),
                "parent": if j.parent == BASE { -1 } else { j.parent as i64 },
                "axis": [j.axis.x, j.axis.y, j.axis.z],
                "rot": [[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]],
                "trans": [j.placement.trans.x, j.placement.trans.y, j.placement.trans.z],
            })
        })
        .collect();
    let out = serde_json::json!({
        "model": model.name(),
        "gravity": [g.x, g.y, g.z],
        "joints": joints,
    });
    outln!(
        "{}",
        serde_json::to_string_pretty(&out).expect("JSON of numbers")
    );
    Ok(())
}
