//! Builders: a controller or estimator from its configuration and the plant's model, every
//! default derived from the arm computed here (and written back into the configuration).

use std::f64::consts::PI;

use nalgebra::DMatrix;

use super::build_servo::{pd_regulator, servo_lambda, PdGains};
use super::specs::*;
use super::{BuildContext, ControllerSpec, GuardSpec};
use crate::control::{
    parameter_unit, AccelerationSource, AdaptationSignal, AdaptiveComputedTorque, AdaptiveConfig,
    AdaptiveLaw, CompositeConfig, ComputedTorque, ComputedTorqueConfig, ControlError, Controller,
    OpenLoop, OpenLoopConfig, SlotineLi, SlotineLiConfig, WithEstimator,
};
use crate::dynamics::crba::{crba, CrbaWs};
use crate::estimation::{
    Bounds, EnergyLs, Estimator, EstimatorConfig, Forgetting, LsGainConfig, Parameterization,
    TorqueLs, Unknowns,
};
use crate::model::{Model, Payload};

pub(super) fn err(
    field: impl Into<String>,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> ControlError {
    ControlError::Config {
        field: field.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// A constructor's error placed under `path` (the constructors name their fields as their
/// own configuration does, `kp`, `detection.window`; a part lives at, e.g.,
/// `controller.adaptive`).
pub(super) fn rooted(e: ControlError, path: &str) -> ControlError {
    match e {
        ControlError::Config {
            field,
            value,
            expected,
        } => err(format!("{path}.{field}"), value, expected),
        other => other,
    }
}

/// `v` is finite and `> 0`, or an error naming `name`.
pub fn positive(name: &str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(name, v, "a finite number > 0"))
    }
}

/// `v` has one finite entry per joint (`n`), or an error naming `name`.
pub fn per_joint(name: &str, v: &[f64], n: usize) -> Result<(), ControlError> {
    if v.len() != n {
        return Err(err(
            name,
            format!("{v:?} ({} entries)", v.len()),
            format!("{n} entries (one per joint)"),
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(err(name, x, "finite numbers"));
    }
    Ok(())
}

fn frobenius(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The thesis payload `(m, e, delta)` as the last body's inertia.
pub fn payload_inertia(model: &Model, p: &PayloadSpec) -> crate::model::Inertia {
    Payload::thesis("payload", model.dof() - 1, p.m, p.e, p.delta).inertia
}

/// The model a controller believes: the plant's, with `m`'s payload and scale.
pub fn controller_model(
    plant: &Model,
    m: &ControllerModelSpec,
    path: &str,
) -> Result<Model, ControlError> {
    let mut model = plant.clone();
    let model_err = |e: crate::ModelError, f: &str| err(f, e, "a valid model change");
    if let Some(p) = &m.payload {
        positive(&format!("{path}.payload.m"), p.m)?;
        let last = model.dof() - 1;
        model
            .set_body_inertia(last, payload_inertia(&model, p))
            .map_err(|e| model_err(e, &format!("{path}.payload")))?;
    }
    if let Some(k) = m.scale {
        positive(&format!("{path}.scale"), k)?;
        let mut pi = model.parameters();
        pi.iter_mut().for_each(|x| *x *= k);
        model
            .set_parameters(&pi)
            .map_err(|e| model_err(e, &format!("{path}.scale")))?;
    }
    Ok(model)
}

/// What `estimate` names (`"last-body"`, `"all"`, `"payload"`, `"payload-point-mass"`, body
/// names); `what` is the key path in the error.
pub fn unknowns(e: &EstimateSpec, what: &str) -> Result<Unknowns, ControlError> {
    match e {
        EstimateSpec::Named(s) if s == "last-body" => Ok(Unknowns::LastBody),
        EstimateSpec::Named(s) if s == "all" => Ok(Unknowns::AllBodies),
        EstimateSpec::Named(s) if s == "payload" => Ok(Unknowns::Payload),
        EstimateSpec::Named(s) if s == "payload-point-mass" => Ok(Unknowns::PayloadPointMass),
        EstimateSpec::Named(s) => Err(err(
            what,
            format!("'{s}'"),
            "\"last-body\", \"all\", \"payload\", \"payload-point-mass\" or a list of body names",
        )),
        EstimateSpec::Bodies(b) => Ok(Unknowns::Bodies(b.clone())),
    }
}

fn parameterization(
    model: &Model,
    estimate: &EstimateSpec,
    f: FrictionChoice,
    path: &str,
) -> Result<Parameterization, ControlError> {
    Parameterization::new(
        model,
        &unknowns(estimate, &format!("{path}.estimate"))?,
        f.into(),
    )
    .map_err(|e| rooted(e, path))
}

fn bounds(
    par: &Parameterization,
    mode: crate::estimation::BoundsMode,
    entries: &[BoundSpec],
    path: &str,
) -> Result<Bounds, ControlError> {
    let e: Vec<(String, f64, f64)> = entries
        .iter()
        .map(|b| (b.param.clone(), b.lower, b.upper))
        .collect();
    Bounds::named(par.names(), &e, mode).map_err(|e| rooted(e, path))
}

/// Per-parameter gains from a [`GainSpec`], each finite and `>= 0`.
pub fn gains(g: &GainSpec, par: &Parameterization, what: &str) -> Result<Vec<f64>, ControlError> {
    let p = par.count();
    let v: Vec<f64> = match g {
        GainSpec::Scalar(x) => vec![*x; p],
        GainSpec::List(v) => {
            if v.len() != p {
                return Err(err(
                    what,
                    format!("{} entries", v.len()),
                    format!(
                        "{p} entries, one per estimated parameter ({})",
                        par.names().join(", ")
                    ),
                ));
            }
            v.clone()
        }
        GainSpec::ByUnit(u) => par
            .names()
            .iter()
            .map(|n| match parameter_unit(n) {
                "kg" => u.kg,
                "kg m" => u.kg_m,
                "kg m^2" => u.kg_m2,
                _ => u.friction.unwrap_or(u.kg),
            })
            .collect(),
    };
    for (i, x) in v.iter().enumerate() {
        if !(x.is_finite() && *x >= 0.0) {
            return Err(err(
                format!("{what}[{i}] ({})", par.names()[i]),
                x,
                "a finite gain >= 0",
            ));
        }
    }
    Ok(v)
}

fn forgetting(kind: ForgettingKind, lambda0: f64, k0: f64) -> Forgetting {
    match kind {
        ForgettingKind::BoundedGain => Forgetting::BoundedGain {
            rate: lambda0,
            max_norm: k0,
        },
        ForgettingKind::Exponential => Forgetting::Exponential { rate: lambda0 },
        ForgettingKind::None => Forgetting::None,
    }
}

/// Slotine-Li's default `K_D = 2 lambda_i H_ii(q0)`: the bandwidth of the computed-torque
/// laws, from the controller's model at the initial configuration.
pub fn default_kd(model: &Model, lambda: &[f64], q0: &[f64]) -> Result<Vec<f64>, ControlError> {
    let n = model.dof();
    let mut h = DMatrix::zeros(n, n);
    crba(model, &mut CrbaWs::new(model), q0, &mut h)?;
    Ok((0..n).map(|i| 2.0 * lambda[i] * h[(i, i)]).collect())
}

/// Builds the estimator of `spec` at `path` on the controller's model, writing back its
/// derived defaults (`k0`).
pub fn build_estimator(
    spec: &mut EstimatorSpec,
    own: &Model,
    period: f64,
    path: &str,
) -> Result<Box<dyn Estimator>, ControlError> {
    let model = if spec.model.payload.is_some() {
        controller_model(own, &spec.model, &format!("{path}.model"))?
    } else {
        own.clone()
    };
    super::resolve_estimate(&mut spec.estimate, &model);
    spec.friction = spec.friction.resolve(&model);
    let par = parameterization(&model, &spec.estimate, spec.friction, path)?;
    positive(&format!("{path}.filter_hz"), spec.filter_hz)?;
    if spec.gamma0 == GainSpec::default() {
        positive(&format!("{path}.filter_hz"), spec.filter_hz)?;
        spec.gamma0 = GainSpec::ByUnit(super::default_ls_gain(&model, spec.filter_hz, period));
    }
    let g0 = gains(&spec.gamma0, &par, &format!("{path}.gamma0"))?;
    if let Some(i) = g0.iter().position(|x| *x <= 0.0) {
        return Err(err(format!("{path}.gamma0[{i}]"), g0[i], "> 0"));
    }
    let k0 = *spec.k0.get_or_insert(100.0 * frobenius(&g0));
    let cfg = EstimatorConfig {
        filter_bandwidth: 2.0 * PI * spec.filter_hz,
        gain: LsGainConfig {
            initial: g0[0],
            forgetting: forgetting(spec.forgetting, spec.lambda0, k0),
        },
        period,
        bounds: bounds(&par, spec.bounds_mode, &spec.bounds, path)?,
        gate: spec.gate.resolve(
            match spec.kind {
                EstimatorKind::Energy => 1,
                EstimatorKind::Torque => model.dof(),
            },
            2.0 * PI * spec.filter_hz,
            period,
            path,
        )?,
    };
    let at = |e| rooted(e, path);
    let mut est: Box<dyn Estimator> = match spec.kind {
        EstimatorKind::Energy => {
            let mut e = EnergyLs::new(cfg, spec.discretisation, par, model).map_err(at)?;
            e.set_initial_gain(&g0).map_err(at)?;
            Box::new(e)
        }
        EstimatorKind::Torque => {
            let mut e = TorqueLs::new(cfg, par, model).map_err(at)?;
            e.set_initial_gain(&g0).map_err(at)?;
            Box::new(e)
        }
    };
    est.reset();
    Ok(est)
}

/// Builds the controller of `spec` for the arm `plant`, behind the measurement guard with its
/// defaults ([`GuardSpec`], docs/FAULTS.md); fills in the defaults it derives. Errors name
/// the configuration's field under `controller` (e.g. `controller.pd.kp`).
pub fn build_controller(
    plant: &Model,
    spec: &mut ControllerSpec,
    ctx: &BuildContext,
) -> Result<Box<dyn Controller>, ControlError> {
    build_guarded(plant, spec, &mut GuardSpec::default(), ctx)
}

/// [`build_controller`] behind the measurement guard `guard` (its derived fields written
/// back; `guard.enabled = false`: the controller alone). An open-loop controller reads no
/// measurement and is never guarded.
pub fn build_guarded(
    plant: &Model,
    spec: &mut ControllerSpec,
    guard: &mut GuardSpec,
    ctx: &BuildContext,
) -> Result<Box<dyn Controller>, ControlError> {
    let inner = build_unguarded(plant, spec, ctx)?;
    let model = match spec {
        ControllerSpec::Pd(c) => &c.model,
        ControllerSpec::ComputedTorque(c) => &c.model,
        ControllerSpec::Adaptive(a) => &a.model,
        ControllerSpec::Supervisor(s) => &s.model,
        ControllerSpec::OpenLoop(_) => return Ok(inner),
    };
    let own = controller_model(plant, model, "controller.model")?;
    guard.wrap(inner, &own, ctx, "guard")
}

fn build_unguarded(
    plant: &Model,
    spec: &mut ControllerSpec,
    ctx: &BuildContext,
) -> Result<Box<dyn Controller>, ControlError> {
    let n = plant.dof();
    let path = "controller";
    Ok(match spec {
        ControllerSpec::Pd(c) => {
            let own = controller_model(plant, &c.model, "controller.model")?;
            let gains = PdGains {
                kp: &mut c.kp,
                kv: &mut c.kv,
                ki: &mut c.ki,
                integral_limit: &mut c.integral_limit,
                gravity_compensation: c.gravity_compensation,
            };
            let pd = Box::new(pd_regulator(gains, &own, ctx, path)?);
            match &mut c.estimator {
                None => pd,
                Some(e) => Box::new(WithEstimator::new(
                    pd,
                    build_estimator(e, &own, ctx.period, "controller.estimator")?,
                    n,
                )),
            }
        }
        ControllerSpec::ComputedTorque(c) => {
            let own = controller_model(plant, &c.model, "controller.model")?;
            servo_lambda(&mut c.lambda, &own, ctx, path)?;
            let ct = ComputedTorque::new(
                ComputedTorqueConfig {
                    lambda: c.lambda.clone(),
                },
                own.clone(),
            )
            .map_err(|e| rooted(e, path))?;
            match &mut c.estimator {
                None => Box::new(ct),
                Some(e) => Box::new(WithEstimator::new(
                    Box::new(ct),
                    build_estimator(e, &own, ctx.period, "controller.estimator")?,
                    n,
                )),
            }
        }
        ControllerSpec::Adaptive(a) => build_adaptive_law(plant, a, ctx, path)?,
        ControllerSpec::Supervisor(sv) => Box::new(super::build_supervisor(plant, sv, ctx)?),
        ControllerSpec::OpenLoop(o) => {
            if let Some(f) = &o.file {
                return Err(err(
                    "controller.file",
                    format!("'{f}' (unread)"),
                    "the samples in controller.t and controller.tau (a host reads the file into them; the core reads no files)",
                ));
            }
            let cfg = OpenLoopConfig {
                t: o.t.clone(),
                tau: o.tau.clone(),
            };
            Box::new(OpenLoop::new(&cfg, n, ctx.period).map_err(|e| rooted(e, path))?)
        }
    })
}

/// An adaptive law's default `lambda_i`: the computed-torque laws' `omega_i`
/// ([`super::default_lambda`]), at most the sampling bandwidth times the factor that keeps
/// the loop within it while the estimate carries the payload the arm is sized for and the
/// plant does not ([`super::adaptive_servo_factor`] of [`super::payload_inertia_ratio`]).
pub fn adaptive_lambda(
    model: &Model,
    law: LawKind,
    ctx: &BuildContext,
) -> Result<Vec<f64>, ControlError> {
    let slotine_li_form = matches!(law, LawKind::SlotineLi | LawKind::Composite);
    let wt = super::sampling_bandwidth(ctx.period);
    let rho = super::payload_inertia_ratio(model, ctx.q0)?;
    Ok(super::default_lambda(model, ctx.q0, ctx.period)?
        .iter()
        .zip(&rho)
        .map(|(l, r)| l.min(wt * super::adaptive_servo_factor(*r, slotine_li_form)))
        .collect())
}

/// The adaptation signal of the thesis law or Craig-Hsu-Sastry, its defaults written back
/// (`p_a = 1`, `p_b = 0.01`, the thesis's; `psi = lambda / 2`).
fn act_signal(
    a: &mut AdaptiveSpec,
    n: usize,
    path: &str,
) -> Result<AdaptationSignal, ControlError> {
    let at = |f: &str| format!("{path}.{f}");
    Ok(if a.law == LawKind::Thesis {
        let p_a = a.p_a.get_or_insert_with(|| vec![1.0; n]).clone();
        let p_b = a.p_b.get_or_insert_with(|| vec![0.01; n]).clone();
        per_joint(&at("p_a"), &p_a, n)?;
        per_joint(&at("p_b"), &p_b, n)?;
        AdaptationSignal::Thesis { p_a, p_b }
    } else {
        let lambda = a.lambda.clone();
        let psi = a
            .psi
            .get_or_insert_with(|| lambda.iter().map(|l| 0.5 * l).collect())
            .clone();
        per_joint(&at("psi"), &psi, n)?;
        AdaptationSignal::CraigHsuSastry { psi }
    })
}

/// The weight `c_e` of the servo error in `signal` (the thesis's `4 lambda^3 p_b`,
/// Craig-Hsu-Sastry's `psi`), per joint.
fn act_error_weight(signal: &AdaptationSignal, lambda: &[f64]) -> Vec<f64> {
    match signal {
        AdaptationSignal::Thesis { p_b, .. } => lambda
            .iter()
            .zip(p_b)
            .map(|(l, p)| 4.0 * l.powi(3) * p)
            .collect(),
        AdaptationSignal::CraigHsuSastry { psi } => psi.clone(),
    }
}

/// Builds the adaptive law of `a` at `path` (`controller`, or `controller.adaptive` inside
/// the supervisor); fills in its derived defaults.
pub fn build_adaptive_law(
    plant: &Model,
    a: &mut AdaptiveSpec,
    ctx: &BuildContext,
    path: &str,
) -> Result<Box<dyn AdaptiveLaw>, ControlError> {
    let n = plant.dof();
    let at = |f: &str| format!("{path}.{f}");
    let model = controller_model(plant, &a.model, &at("model"))?;
    if a.lambda.is_empty() {
        a.lambda = adaptive_lambda(&model, a.law, ctx)?;
    }
    servo_lambda(&mut a.lambda, &model, ctx, path)?;
    super::resolve_estimate(&mut a.estimate, &model);
    a.friction = a.friction.resolve(&model);
    let par = parameterization(&model, &a.estimate, a.friction, path)?;
    let signal = match a.law {
        LawKind::Thesis | LawKind::CraigHsuSastry => Some(act_signal(a, n, path)?),
        LawKind::SlotineLi | LawKind::Composite => None,
    };
    if a.gamma == GainSpec::default() {
        // Every law takes the gradient gain; composite adaptation's P(0) also scales its
        // gradient part, and its least-squares part tightens P from there. The adaptive
        // computed-torque laws take it through their own error signal's weight `c_e`.
        a.gamma = GainSpec::ByUnit(match &signal {
            Some(s) => {
                let ce = act_error_weight(s, &a.lambda);
                super::default_act_gradient_gain(&model, &a.lambda, &ce, ctx.q0)?
            }
            None => super::default_gradient_gain(&model, &a.lambda, ctx.q0)?,
        });
    }
    let gamma = gains(&a.gamma, &par, &at("gamma"))?;
    let b = bounds(&par, a.bounds_mode, &a.bounds, path)?;
    let root = |e| rooted(e, path);
    // The thesis law and Craig-Hsu-Sastry have their signal; Slotine-Li and composite none.
    let law: Box<dyn AdaptiveLaw> = match signal {
        Some(signal) => {
            if a.acceleration == AccelerationChoice::Auto {
                a.acceleration = if ctx.acceleration_measured {
                    AccelerationChoice::Measured
                } else {
                    AccelerationChoice::Filtered
                };
            }
            let acceleration = match a.acceleration {
                // (auto is resolved above)
                AccelerationChoice::Measured | AccelerationChoice::Auto => {
                    if !ctx.acceleration_measured {
                        return Err(err(
                            at("acceleration"),
                            "'measured'",
                            "'filtered', or sensors.acceleration = true (ideal sensors)",
                        ));
                    }
                    AccelerationSource::Measured
                }
                AccelerationChoice::Filtered => {
                    let f = *a.acceleration_filter_hz.get_or_insert(20.0);
                    positive(&at("acceleration_filter_hz"), f)?;
                    AccelerationSource::Filtered {
                        bandwidth: 2.0 * PI * f,
                    }
                }
            };
            Box::new(
                AdaptiveComputedTorque::new(
                    AdaptiveConfig {
                        lambda: a.lambda.clone(),
                        signal,
                        gamma,
                        acceleration,
                        period: ctx.period,
                        adapt_every: a.adapt_every,
                        bounds: b,
                    },
                    par,
                    model,
                )
                .map_err(root)?,
            )
        }
        None => {
            // tau = ... - K_D (ed + Lambda e): a PD of kv = K_D, kp = K_D lambda on H.
            let kp_of =
                |kd: &[f64]| -> Vec<f64> { kd.iter().zip(&a.lambda).map(|(k, l)| k * l).collect() };
            let stable = |kd: &[f64]| -> Result<bool, ControlError> {
                Ok(super::coupled_loop_radius(&model, ctx.q0, &kp_of(kd), kd, ctx.period)? < 1.0)
            };
            // The default 2 lambda_i H_ii(q0), or 2 lambda_i m_i(q0) on the apparent inertia
            // where the former's coupled sampled loop is unstable (a light wrist coupled to
            // the forearm).
            let mut ok_kd = default_kd(&model, &a.lambda, ctx.q0)?;
            if !stable(&ok_kd)? {
                let m = super::apparent_inertia(&model, ctx.q0)?;
                ok_kd = a.lambda.iter().zip(&m).map(|(l, m)| 2.0 * l * m).collect();
            }
            if a.kd.is_none() {
                ok_kd = super::build_servo::stable_along_path(&model, ctx, &a.lambda, ok_kd)?;
            }
            let kd = a.kd.get_or_insert_with(|| ok_kd.clone()).clone();
            per_joint(&at("kd"), &kd, n)?;
            super::check_coupled_loop(
                path,
                ("kd lambda", "kd"),
                &model,
                ctx.q0,
                &kp_of(&kd),
                &kd,
                ctx.period,
                (&kp_of(&ok_kd), &ok_kd),
            )?;
            let composite = if a.law == LawKind::Composite {
                let c = a.composite.get_or_insert_with(CompositeSpec::default);
                positive(&at("composite.filter_hz"), c.filter_hz)?;
                let k0 = *c.k0.get_or_insert(10.0 * frobenius(&gamma));
                let initial = gamma
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min)
                    .max(1e-300);
                Some(CompositeConfig {
                    estimator: EstimatorConfig {
                        filter_bandwidth: 2.0 * PI * c.filter_hz,
                        gain: LsGainConfig {
                            initial,
                            forgetting: forgetting(c.forgetting, c.lambda0, k0),
                        },
                        period: ctx.period,
                        bounds: Bounds::unbounded(par.count()),
                        gate: None,
                    },
                    weight: c.weight,
                })
            } else {
                None
            };
            Box::new(
                SlotineLi::new(
                    SlotineLiConfig {
                        lambda: a.lambda.clone(),
                        kd,
                        gamma,
                        period: ctx.period,
                        adapt_every: a.adapt_every,
                        bounds: b,
                        composite,
                    },
                    par,
                    model,
                )
                .map_err(root)?,
            )
        }
    };
    Ok(law)
}
