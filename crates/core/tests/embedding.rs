//! The embedding contract: every controller built from the core's configurations (no
//! scenario file, no sacm-io), stepped from another thread, reset and rerun identically,
//! and a wrong slice length an error rather than a panic.

use std::panic::{catch_unwind, AssertUnwindSafe};

use sacm_core::config::*;
use sacm_core::control::{Controller, DetectionSignal, Measurement, Mode, Reference};
use sacm_core::model::builtin::builtin;
use sacm_core::Model;

const PERIOD: f64 = 1e-3;

/// A wrong-length case: what is wrong, `q`, `qd`, the reference's `q`, the output length.
type LengthCase<'a> = (&'static str, &'a [f64], &'a [f64], &'a [f64], usize);

fn arm() -> Model {
    builtin("thesis-arm-5.40").unwrap()
}

fn ctx(q0: &[f64]) -> BuildContext<'_> {
    BuildContext {
        period: PERIOD,
        q0,
        acceleration_measured: true,
        path: &[],
    }
}

fn estimator() -> EstimatorSpec {
    EstimatorSpec {
        gamma0: GainSpec::Scalar(1.0),
        ..Default::default()
    }
}

fn adaptive(law: LawKind) -> AdaptiveSpec {
    AdaptiveSpec {
        law,
        lambda: vec![10.0; 3],
        gamma: GainSpec::Scalar(0.5),
        ..Default::default()
    }
}

fn supervisor(start: Mode) -> SupervisorSpec {
    SupervisorSpec {
        start,
        pd: PdSpec {
            kp: vec![2000.0; 3],
            kv: vec![200.0; 3],
            gravity_compensation: true,
            ..Default::default()
        },
        estimator: estimator(),
        adaptive: adaptive(LawKind::Composite),
        ..Default::default()
    }
}

/// One configuration of each controller the core builds.
fn every_spec() -> Vec<(&'static str, ControllerSpec)> {
    let pd = PdControllerSpec {
        kp: vec![400.0; 3],
        kv: vec![40.0; 3],
        gravity_compensation: true,
        ..Default::default()
    };
    vec![
        ("pd", ControllerSpec::Pd(pd.clone())),
        (
            "pd+estimator",
            ControllerSpec::Pd(PdControllerSpec {
                estimator: Some(estimator()),
                ..pd
            }),
        ),
        (
            "computed-torque",
            ControllerSpec::ComputedTorque(ComputedTorqueSpec {
                lambda: vec![10.0; 3],
                ..Default::default()
            }),
        ),
        (
            "thesis",
            ControllerSpec::Adaptive(Box::new(adaptive(LawKind::Thesis))),
        ),
        (
            "craig-hsu-sastry",
            ControllerSpec::Adaptive(Box::new(adaptive(LawKind::CraigHsuSastry))),
        ),
        (
            "slotine-li",
            ControllerSpec::Adaptive(Box::new(adaptive(LawKind::SlotineLi))),
        ),
        (
            "composite",
            ControllerSpec::Adaptive(Box::new(adaptive(LawKind::Composite))),
        ),
        (
            "supervisor-pd",
            ControllerSpec::Supervisor(Box::new(supervisor(Mode::Pd))),
        ),
        (
            "supervisor-adaptive",
            ControllerSpec::Supervisor(Box::new(supervisor(Mode::Adaptive))),
        ),
    ]
}

/// Steps `c` over `steps` periods of a fixed, deterministic measurement sequence (a slow
/// sinusoid in every joint, with accelerations and applied torques), returning every torque.
fn drive(c: &mut dyn Controller, steps: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut tau = [0.0; 3];
    let mut last = [0.0; 3];
    for k in 0..steps {
        let t = k as f64 * PERIOD;
        let s = |i: usize| (1.0 + i as f64) * t;
        let q: Vec<f64> = (0..3).map(|i| 0.3 * s(i).sin()).collect();
        let qd: Vec<f64> = (0..3)
            .map(|i| 0.3 * (1.0 + i as f64) * s(i).cos())
            .collect();
        let qdd: Vec<f64> = (0..3)
            .map(|i| -0.3 * (1.0 + i as f64).powi(2) * s(i).sin())
            .collect();
        let y = Measurement {
            q: &q,
            qd: &qd,
            qdd: Some(&qdd),
            tau: (k > 0).then_some(&last[..]),
        };
        let r = Reference {
            q: &[0.1, 0.2, 0.3],
            qd: &[0.0; 3],
            qdd: &[0.0; 3],
        };
        c.step(t, &y, &r, &mut tau).unwrap();
        last = tau;
        out.extend_from_slice(&tau);
    }
    out
}

#[test]
fn every_controller_builds_from_core_configurations_and_steps() {
    let model = arm();
    let q0 = [0.0, 0.0, 0.0];
    for (name, mut spec) in every_spec() {
        let mut c = build_controller(&model, &mut spec, &ctx(&q0))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let tau = drive(c.as_mut(), 200);
        assert!(tau.iter().all(|x| x.is_finite()), "{name}");
        assert!(tau.iter().any(|x| *x != 0.0), "{name}: no torque");
    }
}

#[test]
fn derived_defaults_are_written_back() {
    let model = arm();
    let q0 = [0.0, 0.3, -0.4];
    let mut spec = ControllerSpec::Supervisor(Box::new(supervisor(Mode::Pd)));
    build_controller(&model, &mut spec, &ctx(&q0)).unwrap();
    let ControllerSpec::Supervisor(sv) = spec else {
        unreachable!()
    };
    // K_D = 2 lambda_i H_ii(q0) of the controller's model, from the one core function.
    let kd = default_kd(&model, &[10.0; 3], &q0).unwrap();
    assert_eq!(sv.adaptive.kd.as_deref(), Some(&kd[..]));
    assert!(kd.iter().all(|k| *k > 0.0));
    assert!(sv.estimator.k0.unwrap() > 0.0);
    assert_eq!(sv.detection.lambda.as_deref(), Some(&[10.0; 3][..]));
    assert_eq!(sv.adaptive.estimate, sv.estimator.estimate);
    assert_eq!(sv.adaptive.friction, sv.estimator.friction);
}

/// The detection window is a quarter of the time constant of the filter of the rows the
/// residual is made of (docs/SUPERVISOR.md): the composite law's while it pauses the
/// estimator, else the estimator's; 50 ms for the unfiltered tracking error; a set one kept.
#[test]
fn the_detection_window_follows_the_rows_filter() {
    let model = arm();
    let q0 = [0.0, 0.3, -0.4];
    let window = |edit: &dyn Fn(&mut SupervisorSpec)| {
        let mut sv = supervisor(Mode::Pd);
        edit(&mut sv);
        let mut spec = ControllerSpec::Supervisor(Box::new(sv));
        build_controller(&model, &mut spec, &ctx(&q0)).unwrap();
        let ControllerSpec::Supervisor(sv) = spec else {
            unreachable!()
        };
        sv.detection.window.unwrap()
    };
    let quarter = |hz: f64| 0.25 / (2.0 * std::f64::consts::PI * hz);
    assert_eq!(window(&|_| {}), quarter(5.0));
    assert_eq!(
        window(&|sv| sv.adaptive.composite = Some(CompositeSpec {
            filter_hz: 10.0,
            ..Default::default()
        })),
        quarter(10.0)
    );
    assert_eq!(
        window(&|sv| {
            sv.pause_estimator = false;
            sv.estimator.filter_hz = 2.0;
        }),
        quarter(2.0)
    );
    // A composite spec the law does not use leaves the estimator's rows.
    assert_eq!(
        window(&|sv| {
            sv.adaptive.law = LawKind::SlotineLi;
            sv.adaptive.composite = Some(CompositeSpec {
                filter_hz: 10.0,
                ..Default::default()
            });
        }),
        quarter(5.0)
    );
    // Never below one control period.
    assert_eq!(
        window(&|sv| sv.adaptive.composite = Some(CompositeSpec {
            filter_hz: 1e3,
            ..Default::default()
        })),
        PERIOD
    );
    assert_eq!(
        window(&|sv| sv.detection.signal = DetectionSignal::Tracking),
        0.05
    );
    assert_eq!(window(&|sv| sv.detection.window = Some(0.02)), 0.02);
}

#[test]
fn a_bad_setting_names_its_key_path() {
    let model = arm();
    let q0 = [0.0; 3];
    let mut sv = supervisor(Mode::Pd);
    sv.adaptive.lambda[1] = -1.0;
    let e = build_controller(
        &model,
        &mut ControllerSpec::Supervisor(Box::new(sv)),
        &ctx(&q0),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("controller.adaptive.lambda[1] is -1"), "{e}");
    let mut sv = supervisor(Mode::Pd);
    sv.pd.kp.pop();
    let e = build_controller(
        &model,
        &mut ControllerSpec::Supervisor(Box::new(sv)),
        &ctx(&q0),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("controller.pd.kp"), "{e}");
    // A gain list of the wrong length is refused by name (an empty one is derived).
    let mut spec = ControllerSpec::Adaptive(Box::new(AdaptiveSpec {
        lambda: vec![10.0; 3],
        gamma: GainSpec::List(vec![1.0; 2]),
        ..Default::default()
    }));
    let e = build_controller(&model, &mut spec, &ctx(&q0))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("controller.gamma is 2 entries"), "{e}");
}

#[test]
fn a_controller_steps_from_a_second_thread_as_on_the_first() {
    let model = arm();
    let q0 = [0.0; 3];
    for (name, spec) in every_spec() {
        let mut here = build_controller(&model, &mut spec.clone(), &ctx(&q0)).unwrap();
        let mut there = build_controller(&model, &mut spec.clone(), &ctx(&q0)).unwrap();
        let a = drive(here.as_mut(), 300);
        let b = std::thread::spawn(move || drive(there.as_mut(), 300))
            .join()
            .unwrap();
        let first = a
            .iter()
            .zip(&b)
            .position(|(x, y)| x.to_bits() != y.to_bits());
        assert_eq!(
            first, None,
            "{name}: the second thread differs at torque entry"
        );
    }
}

#[test]
fn reset_then_rerun_gives_identical_torques() {
    let model = arm();
    let q0 = [0.0; 3];
    for (name, mut spec) in every_spec() {
        let mut c = build_controller(&model, &mut spec, &ctx(&q0)).unwrap();
        let a = drive(c.as_mut(), 1500);
        c.reset();
        let b = drive(c.as_mut(), 1500);
        let first = a
            .iter()
            .zip(&b)
            .position(|(x, y)| x.to_bits() != y.to_bits());
        assert_eq!(
            first, None,
            "{name}: reset() then a rerun differs at torque entry"
        );
    }
}

#[test]
fn wrong_slice_lengths_are_errors_not_panics() {
    let model = arm();
    let q0 = [0.0; 3];
    let good = [0.0; 3];
    let short = [0.0; 2];
    for (name, mut spec) in every_spec() {
        let mut c = build_controller(&model, &mut spec, &ctx(&q0)).unwrap();
        let cases: [LengthCase; 4] = [
            ("q", &short, &good, &good, 3),
            ("qd", &good, &short, &good, 3),
            ("reference", &good, &good, &short, 3),
            ("tau", &good, &good, &good, 2),
        ];
        for (what, q, qd, rq, nt) in cases {
            let mut tau = vec![0.0; nt];
            let y = Measurement {
                q,
                qd,
                qdd: Some(&good),
                tau: None,
            };
            let r = Reference {
                q: rq,
                qd: &good,
                qdd: &good,
            };
            let res = catch_unwind(AssertUnwindSafe(|| c.step(0.0, &y, &r, &mut tau)));
            match res {
                Ok(Err(_)) => {}
                Ok(Ok(())) => panic!("{name}: a wrong {what} length was accepted"),
                Err(_) => panic!("{name}: a wrong {what} length panicked"),
            }
        }
    }
}

/// The thesis law handed an estimate whose `H_hat` is not positive definite (as Eq. 5.34
/// once did on the PUMA 560) keeps the last valid estimate and goes on: the step returns a
/// finite torque and the guard counts the action.
#[test]
fn a_handed_over_estimate_with_indefinite_inertia_is_guarded() {
    let model = builtin("puma560").unwrap();
    let q0 = [0.0, 0.8, -1.2, 0.0, 0.6, 0.0];
    // The last body: an estimate the handing-over does not project (a payload estimate
    // would start physically consistent).
    let mut spec = AdaptiveSpec {
        law: LawKind::Thesis,
        lambda: vec![20.0; 6],
        gamma: GainSpec::Scalar(0.1),
        estimate: sacm_core::config::EstimateSpec::Named("last-body".into()),
        ..Default::default()
    };
    let mut law = build_adaptive_law(&model, &mut spec, &ctx(&q0), "controller").unwrap();
    let bad = vec![-10.0; law.estimate().unwrap().len()];
    law.restart_from(&bad);
    let z = [0.0; 6];
    let y = Measurement {
        q: &q0,
        qd: &z,
        qdd: Some(&z),
        tau: None,
    };
    let r = Reference {
        q: &q0,
        qd: &z,
        qdd: &z,
    };
    let mut tau = [0.0; 6];
    law.step(0.0, &y, &r, &mut tau).unwrap();
    assert!(tau.iter().all(|x| x.is_finite()));
    assert!(law.counters().guard_actions >= 1);
}

/// A controller's copy of the arm shares its structure: cloning a model and changing its
/// parameters (a payload) copies no structure (not even the joint and frame names), and a
/// model built anew shares nothing; a friction or armature change copies the joint table for
/// that owner only.
#[test]
fn clones_of_a_model_share_its_structure() {
    use nalgebra::Vector3;
    use sacm_core::model::{Friction, Payload};
    let a = builtin("puma560").unwrap();
    let mut b = a.clone();
    b.attach_payload(Payload::point_mass(
        "p",
        5,
        2.0,
        Vector3::new(0.0, 0.0, 0.1),
    ))
    .unwrap();
    assert!(b.shares_structure_with(&a));
    assert_ne!(a.parameters(), b.parameters());
    assert!(!builtin("puma560").unwrap().shares_structure_with(&a));
    // The builders start every controller's model from a clone of the arm.
    let own = controller_model(&a, &ControllerModelSpec::default(), "controller").unwrap();
    assert!(own.shares_structure_with(&a));
    // The names are the original's, not copies.
    assert!(std::ptr::eq(a.joints(), b.joints()));
    assert!(std::ptr::eq(a.frames(), b.frames()));
    for (x, y) in a.joints().iter().zip(b.joints()) {
        assert!(std::ptr::eq(x.name.as_str(), y.name.as_str()));
        assert!(std::ptr::eq(x.body.as_str(), y.body.as_str()));
    }
    // Friction and armature are each owner's: a change copies the joint table (copy on
    // write) and leaves the original as it was.
    let (friction, armature) = (a.joints()[0].friction, a.armature()[1]);
    let mut c = a.clone();
    let f = Friction {
        viscous: friction.viscous + 1.0,
        coulomb: friction.coulomb + 0.5,
    };
    c.set_friction(0, f).unwrap();
    assert!(!c.shares_structure_with(&a));
    assert_eq!(c.joints()[0].friction, f);
    assert_eq!(a.joints()[0].friction, friction);
    assert!(b.shares_structure_with(&a));
    let mut d = a.clone();
    d.set_armature(1, armature + 0.25).unwrap();
    assert!(!d.shares_structure_with(&a));
    assert_eq!(
        (d.joints()[1].armature, d.armature()[1]),
        (armature + 0.25, armature + 0.25)
    );
    assert_eq!(
        (a.joints()[1].armature, a.armature()[1]),
        (armature, armature)
    );
}

/// A closed loop assembled from the core's configurations alone (rates, plant, sensors,
/// actuators, disturbance, limits, controller; no scenario file).
fn core_simulation(sensors: &SensorSpec) -> Result<sacm_core::sim::Simulation, String> {
    use sacm_core::sim::{plant::Plant, trajectory::SetPoint, SimConfig, Simulation};
    let mut model = arm();
    let plant = PlantSpec {
        viscous: Some(vec![0.5; 3]),
        ..Default::default()
    };
    plant.apply(&mut model).map_err(|e| e.to_string())?;
    let (period, integrator) = RatesSpec::default()
        .build(&model, [&[0.0, 0.5, -0.5][..]])
        .map_err(|e| e.to_string())?;
    let q0 = [0.0, 0.5, -0.5];
    let mut spec = ControllerSpec::Pd(PdControllerSpec {
        kp: vec![400.0; 3],
        kv: vec![40.0; 3],
        gravity_compensation: true,
        ..Default::default()
    });
    let controller = build_controller(&model, &mut spec, &ctx(&q0)).map_err(|e| e.to_string())?;
    let mut disturbance = DisturbanceSpec {
        amplitude_percent: 5.0,
        reference_torque: Some(vec![20.0, 40.0, 10.0]),
        ..Default::default()
    };
    Ok(Simulation {
        cfg: SimConfig {
            duration: 0.5,
            control_period: period,
            integrator,
            max_velocity: LimitsSpec::default().max_velocity().unwrap(),
            velocity_bound: None,
        },
        controller,
        trajectory: Box::new(SetPoint {
            q: vec![0.2, 0.6, -0.4],
        }),
        sensors: sensors.build(3, period, 7).map_err(|e| e.to_string())?,
        actuators: ActuatorSpec {
            torque_limit: Some(vec![100.0; 3]),
        }
        .build(&arm())
        .map_err(|e| e.to_string())?,
        disturbance: disturbance.build(3, None, 8).map_err(|e| e.to_string())?,
        faults: sacm_core::sim::faults::Faults::none(3),
        events: vec![],
        q0: q0.to_vec(),
        qd0: vec![0.0; 3],
        plant: Plant::new(model),
    })
}

#[test]
fn a_whole_simulation_is_assembled_from_core_configurations() {
    let realistic = SensorSpec {
        kind: SensorChoice::Realistic,
        counts_per_rev: Some(131072.0),
        velocity_cutoff_hz: Some(100.0),
        noise_q: 1e-5,
        ..Default::default()
    };
    let mut first = core_simulation(&realistic).unwrap();
    let a = first.run(&mut |_| {});
    assert!(a.stop.is_horizon(), "{:?}", a.stop);
    let e1 = a.tape.column("e1").expect("column e1");
    let last = e1[e1.len() - 1];
    assert!(last.abs() < 0.02, "PD did not settle: e1 = {last}");
    // Built again from the same configurations: the same run, bit for bit.
    let b = core_simulation(&realistic).unwrap().run(&mut |_| {});
    assert_eq!(a.tape.column("q1"), b.tape.column("q1"));
}

#[test]
fn a_bad_loop_setting_names_its_scenario_key() {
    let missing = SensorSpec {
        kind: SensorChoice::Realistic,
        ..Default::default()
    };
    let e = core_simulation(&missing).err().unwrap();
    assert!(e.contains("sensors.counts_per_rev"), "{e}");
    let e = RatesSpec {
        integration_hz: Some(1500.0),
        ..Default::default()
    }
    .build(&arm(), [&[0.0; 3][..]])
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("rates.integration_hz") && e.contains("1500"),
        "{e}"
    );
    let e = DisturbanceSpec {
        amplitude_percent: 5.0,
        ..Default::default()
    }
    .build(3, None, 1)
    .unwrap_err()
    .to_string();
    assert!(e.contains("disturbance.reference_torque"), "{e}");
    let e = ActuatorSpec {
        torque_limit: Some(vec![1.0, -1.0, 1.0]),
    }
    .build(&arm())
    .unwrap_err()
    .to_string();
    assert!(e.contains("actuators.torque_limit[1]"), "{e}");
    let mut model = arm();
    let e = PlantSpec {
        coulomb: Some(vec![0.1, f64::NAN, 0.1]),
        ..Default::default()
    }
    .apply(&mut model)
    .unwrap_err()
    .to_string();
    assert!(e.contains("plant.coulomb"), "{e}");
}

#[test]
fn periodic_refuses_a_missed_deadline_and_a_repeated_instant() {
    use sacm_core::control::{ControlError, Periodic};
    let q0 = [0.0, 0.5, -0.5];
    let (_, spec) = every_spec().remove(0);
    let build = |mut spec: ControllerSpec| build_controller(&arm(), &mut spec, &ctx(&q0)).unwrap();
    let mut c = Periodic::new(build(spec.clone()), PERIOD).unwrap();
    let y = Measurement {
        q: &q0,
        qd: &[0.0; 3],
        qdd: Some(&[0.0; 3]),
        tau: None,
    };
    let r = Reference {
        q: &[0.1, 0.5, -0.5],
        qd: &[0.0; 3],
        qdd: &[0.0; 3],
    };
    let mut tau = [0.0; 3];
    // On the clock, with jitter inside half a period: accepted.
    for k in 0..100 {
        let jitter = if k % 2 == 0 { 0.3 } else { -0.3 } * PERIOD;
        let t = 5.0 + k as f64 * PERIOD + if k > 0 { jitter } else { 0.0 };
        c.step(t, &y, &r, &mut tau).unwrap();
    }
    let last = c.last_instant().unwrap();
    for (what, t) in [
        ("a missed deadline", last + 2.0 * PERIOD),
        ("a repeated instant", last),
        ("time going back", last - PERIOD),
        ("a non-finite instant", f64::NAN),
    ] {
        match c.step(t, &y, &r, &mut tau) {
            Err(ControlError::Period { expected, .. }) => assert_eq!(expected, PERIOD, "{what}"),
            other => panic!("{what}: {other:?}"),
        }
    }
    // After reset the first step is free again and gives the unwrapped controller's torque.
    let mut bare = build(spec);
    c.reset();
    let mut a = [0.0; 3];
    let mut b = [0.0; 3];
    c.step(0.0, &y, &r, &mut a).unwrap();
    bare.reset();
    bare.step(0.0, &y, &r, &mut b).unwrap();
    assert_eq!(a, b);
}
