//! The servo parts every builder shares: the PD regulator with its derived gains, the
//! computed-torque laws' `lambda` and Slotine-Li's `K_D` along the planned path, each checked
//! stable when sampled at the control rate.

use super::build::{err, per_joint, positive, rooted};
use super::specs::PdSpec;
use super::BuildContext;
use crate::control::{ControlError, Pd, PdConfig};
use crate::model::Model;

/// The PD regulator of Eq. 5.23 (gravity compensation from `own`, the controller's model),
/// writing its defaults back: `kp`, `kv` from the arm when empty
/// ([`super::default_pd_gains`]), checked stable when sampled at the control rate.
pub(super) fn pd_regulator(
    gains: PdGains<'_>,
    own: &Model,
    ctx: &BuildContext,
    path: &str,
) -> Result<Pd, ControlError> {
    let n = own.dof();
    // The path only when a gain is derived (given gains are checked at q0, and `working`
    // is then only the error's suggestion).
    let derived = gains.kp.is_empty() || gains.kv.is_empty();
    let along: &[Vec<f64>] = if derived { ctx.path } else { &[] };
    let working = super::default_pd_gains(own, ctx.q0, along, ctx.period)?;
    if gains.kp.is_empty() {
        *gains.kp = working.0.clone();
    }
    if gains.kv.is_empty() {
        *gains.kv = working.1.clone();
    }
    per_joint(&format!("{path}.kp"), gains.kp, n)?;
    per_joint(&format!("{path}.kv"), gains.kv, n)?;
    super::check_coupled_loop(
        path,
        ("kp", "kv"),
        own,
        ctx.q0,
        gains.kp,
        gains.kv,
        ctx.period,
        (&working.0, &working.1),
    )?;
    let cfg = PdConfig {
        kp: gains.kp.to_vec(),
        kv: gains.kv.to_vec(),
        ki: gains.ki.get_or_insert_with(|| vec![0.0; n]).clone(),
        integral_limit: gains
            .integral_limit
            .get_or_insert_with(|| vec![0.0; n])
            .clone(),
        period: ctx.period,
    };
    Pd::new(cfg, n, gains.gravity_compensation.then(|| own.clone())).map_err(|e| rooted(e, path))
}

/// `lambda` of a computed-torque law: derived when empty ([`super::default_lambda`]), one per
/// joint, and its sampled loop `qdd = -lambda^2 e - 2 lambda ed` stable at the control rate.
pub(super) fn servo_lambda(
    lambda: &mut Vec<f64>,
    own: &Model,
    ctx: &BuildContext,
    path: &str,
) -> Result<(), ControlError> {
    let ok = super::default_lambda(own, ctx.q0, ctx.period)?;
    if lambda.is_empty() {
        *lambda = ok.clone();
    }
    per_joint(&format!("{path}.lambda"), lambda, own.dof())?;
    // qdd = -lambda^2 e - 2 lambda ed sampled with a hold: stable iff 2 lambda T < 2 and
    // lambda^2 T < 4 lambda (check_sampled_loop with m = 1), i.e. 0 < lambda < 1 / T.
    for (i, &l) in lambda.iter().enumerate() {
        positive(&format!("{path}.lambda[{i}]"), l)?;
        if l * ctx.period >= 1.0 {
            return Err(err(
                format!("{path}.lambda[{i}]"),
                l,
                format!(
                    "< 1 / T = {} rad/s, the limit of the servo loop sampled at {} Hz on joint {} \
                     (e.g. {:.6e})",
                    1.0 / ctx.period,
                    1.0 / ctx.period,
                    i + 1,
                    ok[i]
                ),
            ));
        }
    }
    Ok(())
}

/// The PD fields of [`PdSpec`] and [`super::PdControllerSpec`], the derived ones writable.
pub(super) struct PdGains<'a> {
    pub kp: &'a mut Vec<f64>,
    pub kv: &'a mut Vec<f64>,
    pub ki: &'a mut Option<Vec<f64>>,
    pub integral_limit: &'a mut Option<Vec<f64>>,
    pub gravity_compensation: bool,
}

impl PdSpec {
    pub(super) fn gains(&mut self) -> PdGains<'_> {
        PdGains {
            kp: &mut self.kp,
            kv: &mut self.kv,
            ki: &mut self.ki,
            integral_limit: &mut self.integral_limit,
            gravity_compensation: self.gravity_compensation,
        }
    }
}

/// Slotine-Li's `K_D` (a PD of `kv = K_D`, `kp = K_D lambda` on `H`) lowered where its
/// sampled loop is unstable somewhere on the planned path (`ctx.path`): by the one factor that
/// brings the largest `H(q)^-1 K_D` and `H(q)^-1 K_D Lambda` over the path within the
/// sampling bandwidth's `2 omega_T` and `omega_T^2` (the PD regulator's mode limit,
/// [`super::default_pd_gains`]), then halved while a configuration is still unstable (at
/// most ten times). Where the path keeps the loop stable, `kd` is returned unchanged. The
/// xArm7's `2 lambda_i H_ii(q0)` gave a spectral radius of 4.4 at 3.1 s of its cycle (joints
/// 1 and 3 chattering at the Nyquist rate into their effort limits).
pub(super) fn stable_along_path(
    model: &Model,
    ctx: &BuildContext,
    lambda: &[f64],
    mut kd: Vec<f64>,
) -> Result<Vec<f64>, ControlError> {
    let kp_of = |kd: &[f64]| -> Vec<f64> { kd.iter().zip(lambda).map(|(k, l)| k * l).collect() };
    let unstable = |kd: &[f64]| -> Result<bool, ControlError> {
        let kp = kp_of(kd);
        for q in ctx.path {
            if super::coupled_loop_radius(model, q, &kp, kd, ctx.period)? >= 1.0 {
                return Ok(true);
            }
        }
        Ok(false)
    };
    if ctx.path.is_empty() || !unstable(&kd)? {
        return Ok(kd);
    }
    let wt = super::sampling_bandwidth(ctx.period);
    let [damp, stiff] = super::derive::largest_rates(model, ctx.q0, ctx.path, [&kd, &kp_of(&kd)])?;
    let s = (2.0 * wt / damp).min(wt * wt / stiff).min(1.0);
    kd.iter_mut().for_each(|k| *k *= s);
    for _ in 0..10 {
        if !unstable(&kd)? {
            break;
        }
        kd.iter_mut().for_each(|k| *k *= 0.5);
    }
    Ok(kd)
}
