//! The servo parts every builder shares: the PD regulator with its derived gains, and the
//! computed-torque laws' `lambda`, each checked stable when sampled at the control rate.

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
    let working = super::default_pd_gains(own, ctx.q0, ctx.period)?;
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
