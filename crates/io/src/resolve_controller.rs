//! The controller part of a scenario: regulators, computed torque, the adaptive laws and the
//! on-line estimators, with every default written back into the scenario.

use std::f64::consts::PI;

use nalgebra::DMatrix;
use sacm_core::control::{
    parameter_unit, AccelerationSource, AdaptationSignal, AdaptiveComputedTorque, AdaptiveConfig,
    AdaptiveLaw, CompositeConfig, ComputedTorque, ComputedTorqueConfig, ControlError, Controller,
    DetectionSignal, DetectorConfig, HandBack, IdentificationPhase, Mode, Pd, PdConfig, SlotineLi,
    SlotineLiConfig, Supervisor, SupervisorConfig, SwitchCriterion, WithEstimator,
};
use sacm_core::dynamics::crba::{crba, CrbaWs};
use sacm_core::estimation::{
    Bounds, BoundsMode, EnergyDiscretisation, EnergyLs, Estimator, EstimatorConfig, Forgetting,
    FrictionColumns, LsGainConfig, Parameterization, TorqueLs, Unknowns,
};
use sacm_core::model::Model;

use crate::resolve::{field, one_of, per_joint, positive, thesis_payload};
use crate::scenario::*;
use crate::LoadError;

/// A controller error as a scenario field error, its field placed under `ctx`
/// (`controller`, `controller.estimator`, `controller.composite`).
fn cerr_at(e: ControlError, ctx: &str) -> LoadError {
    match e {
        ControlError::Config {
            field,
            value,
            expected,
        } => {
            let rest = field
                .strip_prefix("controller.")
                .or_else(|| field.strip_prefix("estimator."))
                .unwrap_or(&field);
            LoadError::Field {
                field: format!("{ctx}.{rest}"),
                value,
                expected,
            }
        }
        other => field(ctx, other.to_string(), "a valid controller"),
    }
}

fn cerr(e: ControlError) -> LoadError {
    cerr_at(e, "controller")
}

fn cerr_est(e: ControlError) -> LoadError {
    cerr_at(e, "controller.estimator")
}

fn own_model(plant: &Model, m: &ControllerModelSpec, what: &str) -> Result<Model, LoadError> {
    let mut model = plant.clone();
    if let Some(p) = &m.payload {
        positive(&format!("{what}.payload.m"), p.m)?;
        let last = model.dof() - 1;
        model.set_body_inertia(last, thesis_payload(&model, p))?;
    }
    if let Some(k) = m.scale {
        positive(&format!("{what}.scale"), k)?;
        let mut pi = model.parameters();
        pi.iter_mut().for_each(|x| *x *= k);
        model.set_parameters(&pi)?;
    }
    Ok(model)
}

fn unknowns(e: &EstimateSpec, what: &str) -> Result<Unknowns, LoadError> {
    match e {
        EstimateSpec::Named(s) if s == "last-body" => Ok(Unknowns::LastBody),
        EstimateSpec::Named(s) if s == "all" => Ok(Unknowns::AllBodies),
        EstimateSpec::Named(s) => Err(field(
            what,
            format!("'{s}'"),
            "\"last-body\", \"all\" or a list of body names",
        )),
        EstimateSpec::Bodies(b) => Ok(Unknowns::Bodies(b.clone())),
    }
}

fn friction(s: &str, what: &str) -> Result<FrictionColumns, LoadError> {
    let cols = |viscous, coulomb| FrictionColumns { viscous, coulomb };
    one_of(
        what,
        s,
        &[
            ("none", cols(false, false)),
            ("viscous", cols(true, false)),
            ("coulomb", cols(false, true)),
            ("viscous+coulomb", cols(true, true)),
        ],
    )
}

fn bounds_mode(s: &str, what: &str) -> Result<BoundsMode, LoadError> {
    one_of(
        what,
        s,
        &[
            ("project", BoundsMode::Project),
            ("reset", BoundsMode::Reset),
            ("none", BoundsMode::None),
        ],
    )
}

fn bounds(
    par: &Parameterization,
    mode: &str,
    entries: &[BoundSpec],
    what: &str,
) -> Result<Bounds, LoadError> {
    let mode = bounds_mode(mode, &format!("{what}.bounds_mode"))?;
    let e: Vec<(String, f64, f64)> = entries
        .iter()
        .map(|b| (b.param.clone(), b.lower, b.upper))
        .collect();
    Bounds::named(par.names(), &e, mode).map_err(|e| match e {
        ControlError::Config {
            field: f,
            value,
            expected,
        } => LoadError::Field {
            field: format!("{what}.{f}"),
            value,
            expected,
        },
        other => cerr(other),
    })
}

/// Per-parameter gains from a [`GainSpec`].
fn gains(g: &GainSpec, par: &Parameterization, what: &str) -> Result<Vec<f64>, LoadError> {
    let p = par.count();
    let v: Vec<f64> = match g {
        GainSpec::Scalar(x) => vec![*x; p],
        GainSpec::List(v) => {
            if v.len() != p {
                return Err(field(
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
            return Err(field(
                format!("{what}[{i}] ({})", par.names()[i]),
                x,
                "a finite gain >= 0",
            ));
        }
    }
    Ok(v)
}

fn forgetting(kind: &str, lambda0: f64, k0: f64, what: &str) -> Result<Forgetting, LoadError> {
    Ok(match kind {
        "bounded-gain" => Forgetting::BoundedGain {
            rate: lambda0,
            max_norm: k0,
        },
        "exponential" => Forgetting::Exponential { rate: lambda0 },
        "none" => Forgetting::None,
        other => {
            return Err(field(
                format!("{what}.forgetting"),
                format!("'{other}'"),
                "\"bounded-gain\", \"exponential\" or \"none\"",
            ))
        }
    })
}

fn frobenius(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Builds the estimator of `spec` (filling its defaults).
fn estimator(
    spec: &mut EstimatorSpec,
    controller_model: &Model,
    period: f64,
) -> Result<Box<dyn Estimator>, LoadError> {
    let w = "controller.estimator";
    let model = if spec.model.payload.is_some() {
        own_model(controller_model, &spec.model, &format!("{w}.model"))?
    } else {
        controller_model.clone()
    };
    let par = Parameterization::new(
        &model,
        &unknowns(&spec.estimate, &format!("{w}.estimate"))?,
        friction(&spec.friction, &format!("{w}.friction"))?,
    )
    .map_err(cerr_est)?;
    positive(&format!("{w}.filter_hz"), spec.filter_hz)?;
    let g0 = gains(&spec.gamma0, &par, &format!("{w}.gamma0"))?;
    if let Some(i) = g0.iter().position(|x| *x <= 0.0) {
        return Err(field(format!("{w}.gamma0[{i}]"), g0[i], "> 0"));
    }
    let k0 = *spec.k0.get_or_insert(100.0 * frobenius(&g0));
    let cfg = EstimatorConfig {
        filter_bandwidth: 2.0 * PI * spec.filter_hz,
        gain: LsGainConfig {
            initial: g0[0],
            forgetting: forgetting(&spec.forgetting, spec.lambda0, k0, w)?,
        },
        period,
        bounds: bounds(&par, &spec.bounds_mode, &spec.bounds, w)?,
    };
    let mut est: Box<dyn Estimator> = match spec.kind.as_str() {
        "energy" => {
            let disc = one_of(
                format!("{w}.discretisation"),
                &spec.discretisation,
                &[
                    ("increments", EnergyDiscretisation::Increments),
                    ("thesis", EnergyDiscretisation::Thesis),
                ],
            )?;
            let mut e = EnergyLs::new(cfg, disc, par, model).map_err(cerr_est)?;
            e.set_initial_gain(&g0).map_err(cerr_est)?;
            Box::new(e)
        }
        "torque" => {
            let mut e = TorqueLs::new(cfg, par, model).map_err(cerr_est)?;
            e.set_initial_gain(&g0).map_err(cerr_est)?;
            Box::new(e)
        }
        other => {
            return Err(field(
                format!("{w}.kind"),
                format!("'{other}'"),
                "\"energy\" or \"torque\"",
            ))
        }
    };
    est.reset();
    Ok(est)
}

/// The PD regulator of Eq. 5.23 (no integral action unless given; gravity compensation from
/// `own`, the controller's model), writing its defaults back.
fn pd_regulator(
    kp: &[f64],
    kv: &[f64],
    ki: &mut Option<Vec<f64>>,
    integral_limit: &mut Option<Vec<f64>>,
    gravity_compensation: bool,
    own: &Model,
    period: f64,
) -> Result<Pd, ControlError> {
    let n = own.dof();
    let cfg = PdConfig {
        kp: kp.to_vec(),
        kv: kv.to_vec(),
        ki: ki.get_or_insert_with(|| vec![0.0; n]).clone(),
        integral_limit: integral_limit.get_or_insert_with(|| vec![0.0; n]).clone(),
        period,
    };
    Pd::new(cfg, n, gravity_compensation.then(|| own.clone()))
}

/// Builds the controller of a scenario; fills in the defaults it derives.
pub(crate) fn controller(
    spec: &mut ControllerSpec,
    plant: &Model,
    period: f64,
    q0: &[f64],
    acceleration_measured: bool,
) -> Result<Box<dyn Controller>, LoadError> {
    let n = plant.dof();
    Ok(match spec {
        ControllerSpec::Pd {
            kp,
            kv,
            ki,
            integral_limit,
            gravity_compensation,
            model,
            estimator: est,
        } => {
            let own = own_model(plant, model, "controller.model")?;
            let pd = Box::new(
                pd_regulator(
                    kp,
                    kv,
                    ki,
                    integral_limit,
                    *gravity_compensation,
                    &own,
                    period,
                )
                .map_err(cerr)?,
            );
            match est {
                None => pd,
                Some(e) => Box::new(WithEstimator::new(pd, estimator(e, &own, period)?, n)),
            }
        }
        ControllerSpec::ComputedTorque {
            lambda,
            model,
            estimator: est,
        } => {
            let own = own_model(plant, model, "controller.model")?;
            let ct = Box::new(
                ComputedTorque::new(
                    ComputedTorqueConfig {
                        lambda: lambda.clone(),
                    },
                    own.clone(),
                )
                .map_err(cerr)?,
            );
            match est {
                None => ct,
                Some(e) => Box::new(WithEstimator::new(ct, estimator(e, &own, period)?, n)),
            }
        }
        ControllerSpec::Adaptive(a) => adaptive(a, plant, period, q0, acceleration_measured)?,
        ControllerSpec::Supervisor(sv) => supervisor(sv, plant, period, q0, acceleration_measured)?,
    })
}

/// Moves a field error of `controller.X` to `controller.adaptive.X`.
fn nested(e: LoadError, ctx: &str) -> LoadError {
    match e {
        LoadError::Field {
            field,
            value,
            expected,
        } => LoadError::Field {
            field: match field.strip_prefix("controller.") {
                Some(rest) if !rest.starts_with("estimator") => format!("{ctx}.{rest}"),
                _ => field,
            },
            value,
            expected,
        },
        other => other,
    }
}

fn supervisor(
    sv: &mut SupervisorSpec,
    plant: &Model,
    period: f64,
    q0: &[f64],
    acceleration_measured: bool,
) -> Result<Box<dyn Controller>, LoadError> {
    let n = plant.dof();
    let own = own_model(plant, &sv.model, "controller.model")?;
    // PD mode.
    let pd_spec = &mut sv.pd;
    let pd = pd_regulator(
        &pd_spec.kp,
        &pd_spec.kv,
        &mut pd_spec.ki,
        &mut pd_spec.integral_limit,
        pd_spec.gravity_compensation,
        &own,
        period,
    )
    .map_err(|e| cerr_at(e, "controller.pd"))?;
    let est = estimator(&mut sv.estimator, &own, period)?;
    // The adaptive law estimates what the estimator estimates (the hand-over passes the
    // whole vector), and believes the same a priori model unless it says otherwise.
    sv.adaptive.estimate = sv.estimator.estimate.clone();
    sv.adaptive.friction = sv.estimator.friction.clone();
    if sv.adaptive.model == ControllerModelSpec::default() {
        sv.adaptive.model = sv.model.clone();
    }
    let ad = adaptive_law(&mut sv.adaptive, plant, period, q0, acceleration_measured)
        .map_err(|e| nested(e, "controller.adaptive"))?;
    let par = est.parameterization().clone();
    // Detection.
    let d = &mut sv.detection;
    let signal = one_of(
        "controller.detection.signal",
        d.signal.get_or_insert_with(|| "reference-residual".into()),
        &[
            ("tracking", DetectionSignal::Tracking),
            ("residual", DetectionSignal::Residual),
            ("normalized-residual", DetectionSignal::NormalizedResidual),
            ("reference-residual", DetectionSignal::ReferenceResidual),
        ],
    )?;
    let lambda = d
        .lambda
        .get_or_insert_with(|| sv.adaptive.lambda.clone())
        .clone();
    per_joint("controller.detection.lambda", &lambda, n)?;
    let lmax = lambda.iter().cloned().fold(0.0, f64::max);
    let detector = DetectorConfig {
        window: *d.window.get_or_insert(0.05),
        factor: *d.factor.get_or_insert(4.0),
        floor: *d.floor.get_or_insert(match signal {
            DetectionSignal::Tracking => 1.5e-3 * lmax,
            _ => 0.0,
        }),
        baseline_time: *d.baseline_time.get_or_insert(1.0),
    };
    let reference_time = *d.reference_time.get_or_insert(1.0);
    let reversal_speed = *d.reversal_speed.get_or_insert(0.05);
    let reversal_hold = *d.reversal_hold.get_or_insert(0.1);
    let dwell_adaptive = *d.dwell.get_or_insert(1.0);
    // Switch back.
    let b = &mut sv.switch_back;
    let tol = b.tolerance.get_or_insert(GainSpec::ByUnit(GainByUnit {
        kg: 0.3,
        kg_m: 0.1,
        kg_m2: 0.5,
        friction: Some(2.0),
    }));
    let tolerance = gains(tol, &par, "controller.switch_back.tolerance")?;
    let disturbance_bound = b
        .disturbance_bound
        .get_or_insert_with(|| vec![0.0; n])
        .clone();
    per_joint(
        "controller.switch_back.disturbance_bound",
        &disturbance_bound,
        n,
    )?;
    let criterion = match b
        .criterion
        .get_or_insert_with(|| "ultimate-bound".into())
        .as_str()
    {
        "none" => SwitchCriterion::None,
        "ultimate-bound" => SwitchCriterion::UltimateBound {
            servo_tolerance: *b.servo_tolerance.get_or_insert(0.05),
            confidence: *b.confidence.get_or_insert(2.0),
        },
        "thesis" => {
            let (pa0, pb0) = (sv.adaptive.p_a.clone(), sv.adaptive.p_b.clone());
            let p_a = b
                .p_a
                .get_or_insert_with(|| pa0.unwrap_or_else(|| vec![1.0; n]))
                .clone();
            let p_b = b
                .p_b
                .get_or_insert_with(|| pb0.unwrap_or_else(|| vec![0.01; n]))
                .clone();
            SwitchCriterion::Thesis {
                lambda: sv.adaptive.lambda.clone(),
                p_a,
                p_b,
                vdot_max: *b.vdot_max.get_or_insert(0.0),
            }
        }
        other => {
            return Err(field(
                "controller.switch_back.criterion",
                format!("'{other}'"),
                "\"ultimate-bound\", \"thesis\" or \"none\"",
            ))
        }
    };
    let start = one_of(
        "controller.start",
        &sv.start,
        &[("pd", Mode::Pd), ("adaptive", Mode::Adaptive)],
    )?;
    let hand_back = one_of(
        "controller.hand_back",
        &sv.hand_back,
        &[
            ("estimator", HandBack::Estimator),
            ("adaptive", HandBack::Adaptive),
        ],
    )?;
    let cfg = SupervisorConfig {
        period,
        lambda,
        signal,
        reference_time,
        reversal_speed,
        reversal_hold,
        detector,
        dwell_adaptive,
        dwell_pd: *b.dwell.get_or_insert(2.0),
        stationarity_window: *b.window.get_or_insert(1.0),
        check_period: *b.check_period.get_or_insert(0.01),
        tolerance,
        residual_factor: *b.residual_factor.get_or_insert(3.0),
        hold: *b.hold.get_or_insert(0.1),
        criterion,
        disturbance_bound,
        blend: sv.blend,
        // The identification phase is on by default (measured better than the direct
        // switch, docs/SUPERVISOR.md); duration 0 turns it off.
        identification: {
            let i = sv.identification.get_or_insert(IdentificationSpec {
                duration: 2.0,
                gain_scale: 3.0,
            });
            Some(IdentificationPhase {
                duration: i.duration,
                gain_scale: i.gain_scale,
            })
        },
        start,
        hand_back,
        pause_estimator: sv.pause_estimator,
    };
    Ok(Box::new(
        Supervisor::new(cfg, pd, est, ad, own).map_err(cerr)?,
    ))
}

fn adaptive(
    a: &mut AdaptiveSpec,
    plant: &Model,
    period: f64,
    q0: &[f64],
    acceleration_measured: bool,
) -> Result<Box<dyn Controller>, LoadError> {
    Ok(adaptive_law(a, plant, period, q0, acceleration_measured)?)
}

fn adaptive_law(
    a: &mut AdaptiveSpec,
    plant: &Model,
    period: f64,
    q0: &[f64],
    acceleration_measured: bool,
) -> Result<Box<dyn AdaptiveLaw>, LoadError> {
    let n = plant.dof();
    let w = "controller";
    per_joint("controller.lambda", &a.lambda, n)?;
    let model = own_model(plant, &a.model, "controller.model")?;
    let par = Parameterization::new(
        &model,
        &unknowns(&a.estimate, "controller.estimate")?,
        friction(&a.friction, "controller.friction")?,
    )
    .map_err(cerr)?;
    let gamma = gains(&a.gamma, &par, "controller.gamma")?;
    let b = bounds(&par, &a.bounds_mode, &a.bounds, w)?;
    let ct_law = |signal: AdaptationSignal,
                  a: &mut AdaptiveSpec|
     -> Result<Box<dyn AdaptiveLaw>, LoadError> {
        let acceleration = match a.acceleration.as_str() {
            "measured" => {
                if !acceleration_measured {
                    return Err(field(
                        "controller.acceleration",
                        "'measured'",
                        "'filtered', or sensors.acceleration = true (ideal sensors)",
                    ));
                }
                AccelerationSource::Measured
            }
            "filtered" => {
                let f = *a.acceleration_filter_hz.get_or_insert(20.0);
                positive("controller.acceleration_filter_hz", f)?;
                AccelerationSource::Filtered {
                    bandwidth: 2.0 * PI * f,
                }
            }
            other => {
                return Err(field(
                    "controller.acceleration",
                    format!("'{other}'"),
                    "\"measured\" or \"filtered\"",
                ))
            }
        };
        Ok(Box::new(
            AdaptiveComputedTorque::new(
                AdaptiveConfig {
                    lambda: a.lambda.clone(),
                    signal,
                    gamma: gamma.clone(),
                    acceleration,
                    period,
                    adapt_every: a.adapt_every,
                    bounds: b.clone(),
                },
                par.clone(),
                model.clone(),
            )
            .map_err(cerr)?,
        ))
    };
    match a.law.as_str() {
        "thesis" => {
            let p_a = a.p_a.get_or_insert_with(|| vec![1.0; n]).clone();
            let p_b = a.p_b.get_or_insert_with(|| vec![0.01; n]).clone();
            per_joint("controller.p_a", &p_a, n)?;
            per_joint("controller.p_b", &p_b, n)?;
            ct_law(AdaptationSignal::Thesis { p_a, p_b }, a)
        }
        "craig-hsu-sastry" => {
            let lambda = a.lambda.clone();
            let psi = a
                .psi
                .get_or_insert_with(|| lambda.iter().map(|l| 0.5 * l).collect())
                .clone();
            per_joint("controller.psi", &psi, n)?;
            ct_law(AdaptationSignal::CraigHsuSastry { psi }, a)
        }
        "slotine-li" | "composite" => {
            let kd = match &a.kd {
                Some(kd) => kd.clone(),
                None => {
                    // K_D = 2 lambda_i H_ii(q0): the bandwidth of the computed-torque laws.
                    let mut h = DMatrix::zeros(n, n);
                    crba(&model, &mut CrbaWs::new(&model), q0, &mut h)
                        .map_err(|e| cerr(e.into()))?;
                    let kd: Vec<f64> = (0..n).map(|i| 2.0 * a.lambda[i] * h[(i, i)]).collect();
                    a.kd = Some(kd.clone());
                    kd
                }
            };
            per_joint("controller.kd", &kd, n)?;
            let composite = if a.law == "composite" {
                let c = a.composite.get_or_insert_with(CompositeSpec::default);
                positive("controller.composite.filter_hz", c.filter_hz)?;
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
                            forgetting: forgetting(
                                &c.forgetting,
                                c.lambda0,
                                k0,
                                "controller.composite",
                            )?,
                        },
                        period,
                        bounds: Bounds::unbounded(par.count()),
                    },
                    weight: c.weight,
                })
            } else {
                None
            };
            Ok(Box::new(
                SlotineLi::new(
                    SlotineLiConfig {
                        lambda: a.lambda.clone(),
                        kd,
                        gamma: gamma.clone(),
                        period,
                        adapt_every: a.adapt_every,
                        bounds: b.clone(),
                        composite,
                    },
                    par.clone(),
                    model.clone(),
                )
                .map_err(cerr)?,
            ))
        }
        other => Err(field(
            "controller.law",
            format!("'{other}'"),
            "\"thesis\", \"craig-hsu-sastry\", \"slotine-li\" or \"composite\"",
        )),
    }
}
