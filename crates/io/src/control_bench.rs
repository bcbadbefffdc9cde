//! The cases of `sacm bench control` and of the criterion bench `control`: one step of each
//! adaptive law and one update of each estimator, on a model with the chosen bodies
//! estimated. Gains are small so that the estimates stay near the truth over the random
//! states (the cost of a step does not depend on them).

use sacm_core::control::{
    AccelerationSource, AdaptationSignal, AdaptiveComputedTorque, AdaptiveConfig, AdaptiveLaw,
    CompositeConfig, ComputedTorque, ComputedTorqueConfig, ControlError, Controller,
    DetectionSignal, DetectorConfig, HandBack, Measurement, Mode, Pd, PdConfig, Reference,
    SlotineLi, SlotineLiConfig, Supervisor, SupervisorConfig, SwitchCriterion,
};
use sacm_core::estimation::{
    Bounds, EnergyDiscretisation, EnergyLs, Estimator, EstimatorConfig, Forgetting,
    FrictionColumns, LsGainConfig, Parameterization, TorqueLs, Unknowns,
};
use sacm_core::model::Model;

const PERIOD: f64 = 1e-3;

/// A benchmark case: a controller step, an estimator update, or both (the thesis's
/// adaptive mode with its PD-mode estimator running beside it).
pub enum Case {
    Controller(Box<dyn Controller>),
    Estimator(Box<dyn Estimator>),
    Pair(Box<dyn Controller>, Box<dyn Estimator>),
}

impl Case {
    /// One control period at the state `(q, qd, qdd)`.
    pub fn step(
        &mut self,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        match self {
            Case::Controller(c) => c.step(0.0, y, r, tau),
            Case::Estimator(e) => e.update(y, y.tau.unwrap_or(tau)),
            Case::Pair(c, e) => {
                c.step(0.0, y, r, tau)?;
                e.update(y, y.tau.unwrap_or(tau))
            }
        }
    }
}

fn est_config(p: usize) -> EstimatorConfig {
    EstimatorConfig {
        filter_bandwidth: 30.0,
        gain: LsGainConfig {
            initial: 1e-6,
            forgetting: Forgetting::BoundedGain {
                rate: 1.0,
                max_norm: 1e-3,
            },
        },
        period: PERIOD,
        bounds: Bounds::unbounded(p),
        gate: None,
    }
}

/// The named cases for `model` with `unknowns` estimated (no friction columns).
pub fn cases(model: &Model, unknowns: &Unknowns) -> Result<Vec<(String, Case)>, ControlError> {
    let n = model.dof();
    let par = Parameterization::new(model, unknowns, FrictionColumns::default())?;
    let p = par.count();
    let adaptive = |signal: AdaptationSignal| -> Result<AdaptiveComputedTorque, ControlError> {
        AdaptiveComputedTorque::new(
            AdaptiveConfig {
                lambda: vec![10.0; n],
                signal,
                gamma: vec![1e-9; p],
                acceleration: AccelerationSource::Measured,
                period: PERIOD,
                adapt_every: 1,
                bounds: Bounds::unbounded(p),
            },
            par.clone(),
            model.clone(),
        )
    };
    let thesis = || {
        adaptive(AdaptationSignal::Thesis {
            p_a: vec![1.0; n],
            p_b: vec![0.01; n],
        })
    };
    let sl = |composite: bool| {
        SlotineLi::new(
            SlotineLiConfig {
                lambda: vec![10.0; n],
                kd: vec![10.0; n],
                gamma: vec![1e-9; p],
                period: PERIOD,
                adapt_every: 1,
                bounds: Bounds::unbounded(p),
                composite: composite.then(|| CompositeConfig {
                    estimator: est_config(p),
                    weight: 1.0,
                }),
            },
            par.clone(),
            model.clone(),
        )
    };
    let energy = |d| EnergyLs::new(est_config(p), d, par.clone(), model.clone());
    // The supervisor with everything running: in adaptive mode the composite law (which
    // identifies with its own filtered torque rows; the separate estimator paused, the
    // default, or running) and the change detector on the default reference-residual signal
    // (its threshold out of reach, so the mode stays); in PD mode the regulator with gravity
    // compensation, the estimator, the stationarity test and the ultimate-bound criterion at
    // every check instant.
    let supervisor = |start: Mode,
                      pause_estimator: bool,
                      estimator: Box<dyn Estimator>,
                      law: Box<dyn AdaptiveLaw>|
     -> Result<Supervisor, ControlError> {
        let pd = Pd::new(
            PdConfig {
                kp: vec![100.0; n],
                kv: vec![20.0; n],
                ki: vec![1.0; n],
                integral_limit: vec![10.0; n],
                period: PERIOD,
            },
            n,
            Some(model.clone()),
        )?;
        let cfg = SupervisorConfig {
            period: PERIOD,
            lambda: vec![10.0; n],
            // The default monitor: the prediction error against the lagging reference estimate,
            // with the reversal mask.
            signal: DetectionSignal::ReferenceResidual,
            reference_time: 1.0,
            reversal_speed: 0.05,
            reversal_hold: 0.1,
            detector: DetectorConfig {
                window: 0.05,
                factor: 4.0,
                floor: f64::MAX,
                baseline_time: 1.0,
                threshold: sacm_core::control::Threshold::Factor,
            },
            dwell_adaptive: 0.0,
            dwell_pd: 0.0,
            stationarity_window: 0.02,
            check_period: PERIOD,
            tolerance: vec![1e300; p],
            detection_floor_tolerance: vec![1e300; p],
            stationarity: sacm_core::control::StationarityMeasure::Parameters,
            residual_factor: f64::INFINITY,
            hold: 1e9,
            criterion: SwitchCriterion::UltimateBound {
                servo_tolerance: -1.0,
                confidence: 2.0,
            },
            disturbance_bound: vec![1.0; n],
            blend: 0.0,
            identification: None,
            start,
            hand_back: HandBack::Estimator,
            pause_estimator,
            safe_mode_exit: Default::default(),
        };
        Supervisor::new(cfg, pd, estimator, law, model.clone())
    };
    let composite_supervisor = |start: Mode, pause_estimator: bool| {
        supervisor(
            start,
            pause_estimator,
            Box::new(TorqueLs::new(est_config(p), par.clone(), model.clone())?),
            Box::new(sl(true)?),
        )
    };
    Ok(vec![
        (
            "computed-torque".into(),
            Case::Controller(Box::new(ComputedTorque::new(
                ComputedTorqueConfig {
                    lambda: vec![10.0; n],
                },
                model.clone(),
            )?)),
        ),
        (
            "adaptive-thesis".into(),
            Case::Controller(Box::new(thesis()?)),
        ),
        (
            "craig-hsu-sastry".into(),
            Case::Controller(Box::new(adaptive(AdaptationSignal::CraigHsuSastry {
                psi: vec![5.0; n],
            })?)),
        ),
        ("slotine-li".into(), Case::Controller(Box::new(sl(false)?))),
        ("composite".into(), Case::Controller(Box::new(sl(true)?))),
        (
            "energy-ls".into(),
            Case::Estimator(Box::new(energy(EnergyDiscretisation::Increments)?)),
        ),
        (
            "energy-ls-thesis".into(),
            Case::Estimator(Box::new(energy(EnergyDiscretisation::Thesis)?)),
        ),
        (
            "torque-ls".into(),
            Case::Estimator(Box::new(TorqueLs::new(
                est_config(p),
                par.clone(),
                model.clone(),
            )?)),
        ),
        (
            "supervisor".into(),
            Case::Controller(Box::new(composite_supervisor(Mode::Adaptive, true)?)),
        ),
        (
            "supervisor-estimator-running".into(),
            Case::Controller(Box::new(composite_supervisor(Mode::Adaptive, false)?)),
        ),
        (
            "supervisor-pd-mode".into(),
            Case::Controller(Box::new(composite_supervisor(Mode::Pd, true)?)),
        ),
        (
            // The thesis's own architecture in adaptive mode: its law (Eq. 4.77) and the
            // energy estimator beside it, both running, and the monitor.
            "supervisor-thesis-law+energy-ls".into(),
            Case::Controller(Box::new(supervisor(
                Mode::Adaptive,
                true,
                Box::new(energy(EnergyDiscretisation::Increments)?),
                Box::new(thesis()?),
            )?)),
        ),
        (
            "thesis-law+energy-ls".into(),
            Case::Pair(
                Box::new(thesis()?),
                Box::new(energy(EnergyDiscretisation::Increments)?),
            ),
        ),
    ])
}
