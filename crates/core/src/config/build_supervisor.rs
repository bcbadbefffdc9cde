//! The switching supervisor's builder: its PD regulator, estimator and adaptive law from
//! [`super::build`], the detection, switch-back and identification settings from
//! [`SupervisorSpec`], every derived default written back.

use super::build::{
    build_adaptive_law, build_estimator, controller_model, gains, per_joint, rooted,
};
use super::build_servo::pd_regulator;
use super::specs::{ControllerModelSpec, GainSpec, LawKind};
use super::supervisor_specs::{CriterionKind, SupervisorSpec};
use super::BuildContext;
use crate::control::{
    ControlError, DetectionSignal, DetectorConfig, IdentificationPhase, Supervisor,
    SupervisorConfig, SwitchCriterion,
};
use crate::model::Model;

/// Builds the switching supervisor of `sv` (at `controller`); fills in its derived defaults.
pub fn build_supervisor(
    plant: &Model,
    sv: &mut SupervisorSpec,
    ctx: &BuildContext,
) -> Result<Supervisor, ControlError> {
    let n = plant.dof();
    let own = controller_model(plant, &sv.model, "controller.model")?;
    let pd = pd_regulator(sv.pd.gains(), &own, ctx, "controller.pd")?;
    let est = build_estimator(&mut sv.estimator, &own, ctx.period, "controller.estimator")?;
    // The adaptive law estimates what the estimator estimates (the hand-over passes the
    // whole vector), and believes the same a priori model unless it says otherwise.
    sv.adaptive.estimate = sv.estimator.estimate.clone();
    sv.adaptive.friction = sv.estimator.friction;
    if sv.adaptive.model == ControllerModelSpec::default() {
        sv.adaptive.model = sv.model.clone();
    }
    let ad = build_adaptive_law(plant, &mut sv.adaptive, ctx, "controller.adaptive")?;
    let par = est.parameterization().clone();
    // Detection.
    let d = &mut sv.detection;
    let lambda = d
        .lambda
        .get_or_insert_with(|| sv.adaptive.lambda.clone())
        .clone();
    per_joint("controller.detection.lambda", &lambda, n)?;
    let lmax = lambda.iter().cloned().fold(0.0, f64::max);
    let window = *d.window.get_or_insert_with(|| match d.signal {
        DetectionSignal::Tracking => 0.05,
        _ => {
            // The rows the residual is made of: the composite law's own while it pauses the
            // estimator, else the estimator's.
            let hz = match (sv.adaptive.law, &sv.adaptive.composite, sv.pause_estimator) {
                (LawKind::Composite, Some(c), true) => c.filter_hz,
                _ => sv.estimator.filter_hz,
            };
            (0.25 / (2.0 * std::f64::consts::PI * hz)).max(ctx.period)
        }
    });
    if d.threshold == super::ThresholdKind::FalseAlarmRate {
        let alpha = d.false_alarm_rate * window / 3600.0;
        if !(alpha > 0.0 && alpha < 0.5) {
            return Err(ControlError::Config {
                field: "controller.detection.false_alarm_rate".into(),
                value: d.false_alarm_rate.to_string(),
                expected: format!(
                    "false alarms per hour > 0 and below one per two windows ({} per hour)",
                    1800.0 / window
                ),
            });
        }
    }
    let detector = DetectorConfig {
        window,
        factor: d.factor,
        floor: *d.floor.get_or_insert(match d.signal {
            DetectionSignal::Tracking => 1.5e-3 * lmax,
            _ => 0.0,
        }),
        baseline_time: d.baseline_time,
        threshold: match d.threshold {
            super::ThresholdKind::Factor => crate::control::Threshold::Factor,
            super::ThresholdKind::FalseAlarmRate => crate::control::Threshold::Spread {
                z: crate::control::z_for_false_alarm_rate(d.false_alarm_rate, window),
            },
        },
    };
    // Switch back.
    let b = &mut sv.switch_back;
    if b.tolerance == GainSpec::default() {
        b.tolerance = GainSpec::ByUnit(super::default_tolerance(&own, ctx.q0)?);
    }
    let tolerance = gains(&b.tolerance, &par, "controller.switch_back.tolerance")?;
    if d.floor_tolerance == GainSpec::default() {
        d.floor_tolerance = GainSpec::ByUnit(super::default_tolerance(&own, ctx.q0)?);
    }
    let detection_floor_tolerance = gains(
        &d.floor_tolerance,
        &par,
        "controller.detection.floor_tolerance",
    )?;
    let disturbance_bound = b
        .disturbance_bound
        .get_or_insert_with(|| vec![0.0; n])
        .clone();
    per_joint(
        "controller.switch_back.disturbance_bound",
        &disturbance_bound,
        n,
    )?;
    let criterion = match b.criterion {
        CriterionKind::None => SwitchCriterion::None,
        CriterionKind::UltimateBound => SwitchCriterion::UltimateBound {
            servo_tolerance: b.servo_tolerance,
            confidence: b.confidence,
        },
        CriterionKind::PeakBound => SwitchCriterion::PeakBound {
            servo_tolerance: b.servo_tolerance,
            confidence: b.confidence,
        },
        CriterionKind::Thesis => {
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
                vdot_max: b.vdot_max,
            }
        }
    };
    let cfg = SupervisorConfig {
        period: ctx.period,
        lambda,
        signal: d.signal,
        reference_time: d.reference_time,
        reversal_speed: d.reversal_speed,
        reversal_hold: d.reversal_hold,
        detector,
        dwell_adaptive: d.dwell,
        dwell_pd: b.dwell,
        stationarity_window: b.window,
        stationarity: b.stationarity,
        check_period: b.check_period,
        tolerance,
        detection_floor_tolerance,
        residual_factor: b.residual_factor,
        hold: b.hold,
        criterion,
        disturbance_bound,
        blend: sv.blend,
        identification: Some(IdentificationPhase {
            duration: sv.identification.duration,
            gain_scale: sv.identification.gain_scale,
        }),
        start: sv.start,
        hand_back: sv.hand_back,
        pause_estimator: sv.pause_estimator,
        safe_mode_exit: sv.safe_mode_exit,
    };
    Supervisor::new(cfg, pd, est, ad, own).map_err(|e| rooted(e, "controller"))
}
