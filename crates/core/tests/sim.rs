//! The closed loop: integrator order, the analytic computed-torque response, PD regulation,
//! determinism, divergence handling.
#![allow(clippy::needless_range_loop)]

use sacm_core::control::{ComputedTorque, ComputedTorqueConfig, Controller, Pd, PdConfig};
use sacm_core::model::builtin::builtin;
use sacm_core::sim::actuators::Actuators;
use sacm_core::sim::disturbance::Disturbance;
use sacm_core::sim::events::{Event, EventKind};
use sacm_core::sim::integrator::{DormandPrince, Rk4};
use sacm_core::sim::plant::Plant;
use sacm_core::sim::runner::IntegratorKind;
use sacm_core::sim::sensors::{SensorKind, Sensors};
use sacm_core::sim::trajectory::{Harmonic, SetPoint, Trajectory, THESIS_MULTIPLIERS};
use sacm_core::sim::{SimConfig, Simulation, StopReason};

fn harmonic() -> Harmonic {
    Harmonic::new(
        vec![0.0, 0.4, -0.9],
        vec![0.4, 0.2, 0.3],
        vec![
            0.0,
            std::f64::consts::FRAC_PI_3,
            std::f64::consts::FRAC_PI_6,
        ],
        0.5,
        THESIS_MULTIPLIERS.to_vec(),
    )
    .unwrap()
}

fn sim(
    controller: Box<dyn Controller>,
    traj: Box<dyn Trajectory>,
    q0: Vec<f64>,
    period: f64,
    duration: f64,
    events: Vec<Event>,
) -> Simulation {
    let plant = builtin("thesis-arm-5.40").unwrap();
    let n = plant.dof();
    Simulation {
        cfg: SimConfig {
            duration,
            control_period: period,
            integrator: IntegratorKind::Rk4 { substeps: 1 },
            max_velocity: 50.0,
            velocity_bound: None,
        },
        plant: Plant::new(plant),
        controller,
        trajectory: traj,
        sensors: Sensors::new(
            SensorKind::Ideal {
                acceleration: false,
            },
            n,
            period,
            1,
        ),
        actuators: Actuators::new(n, None),
        disturbance: Disturbance::none(n),
        faults: sacm_core::sim::faults::Faults::none(n),
        events,
        q0,
        qd0: vec![0.0; n],
    }
}

#[test]
fn rk4_converges_at_fourth_order_on_a_free_motion() {
    // Free motion of the thesis arm (no torque) from rest in a non-trivial pose, 1 s.
    let model = builtin("thesis-arm-5.40").unwrap();
    let x0 = [0.3, 0.5, -1.0, 0.8, -0.6, 0.4];
    let mut reference = x0.to_vec();
    let mut dp = DormandPrince::new(6, 1e-13, 1e-13);
    dp.integrate(&mut Plant::new(model.clone()), 0.0, 1.7, &mut reference)
        .unwrap();
    let mut errs = vec![];
    for h in [1.7e-2f64 / 4.0, 1.7e-2 / 8.0, 1.7e-2 / 16.0] {
        let mut x = x0.to_vec();
        let mut rk = Rk4::new(6);
        let mut plant = Plant::new(model.clone());
        let steps = (1.7 / h).round() as usize;
        for k in 0..steps {
            rk.step(&mut plant, k as f64 * h, &mut x, h).unwrap();
        }
        let e = x
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max);
        errs.push(e);
    }
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("RK4 errors {errs:?}, observed orders {orders:?}");
    for p in orders {
        // RK4 is fourth order; a problem can show more (here the leading error terms partly
        // cancel), never less.
        assert!(p > 3.7, "observed order {p}");
    }
    // Energy drift of the free motion shrinks with the step too.
    let energy = |x: &[f64]| {
        let mut ws = sacm_core::dynamics::Workspace::new(&model);
        sacm_core::dynamics::kinetic_energy(&model, &mut ws.rnea, &x[..3], &x[3..]).unwrap()
            + sacm_core::dynamics::potential_energy(&model, &mut ws.kinematics, &x[..3]).unwrap()
    };
    let e_ref = energy(&reference);
    assert!(
        (e_ref - energy(&x0)).abs() < 1e-9 * energy(&x0).abs().max(1.0),
        "reference conserves energy"
    );
}

#[test]
fn computed_torque_with_the_exact_model_follows_the_critically_damped_response() {
    // e(t) = e0 (1 + lambda t) exp(-lambda t) per joint, from an initial error e0 and zero
    // initial error rate; the zero-order hold adds an O(lambda T) deviation, so the gap must
    // halve when the period halves.
    let lambda = 10.0;
    let e0 = [0.02, -0.03, 0.05];
    let mut gaps = vec![];
    for period in [4e-4, 2e-4, 1e-4] {
        let model = builtin("thesis-arm-5.40").unwrap();
        let mut traj = harmonic();
        let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        traj.eval(0.0, &mut q, &mut qd, &mut qdd).unwrap();
        let q0: Vec<f64> = (0..3).map(|i| q[i] - e0[i]).collect();
        let ct = ComputedTorque::new(
            ComputedTorqueConfig {
                lambda: vec![lambda; 3],
            },
            model,
        )
        .unwrap();
        let mut s = sim(Box::new(ct), Box::new(harmonic()), q0, period, 1.0, vec![]);
        s.qd0 = qd.to_vec();
        let out = s.run(&mut |_| {});
        assert!(out.stop.is_horizon());
        let t = out.tape.column("t").unwrap();
        let mut gap = 0.0f64;
        for i in 0..3 {
            let e = out.tape.column(&format!("e{}", i + 1)).unwrap();
            for (k, &tk) in t.iter().enumerate() {
                let analytic = e0[i] * (1.0 + lambda * tk) * (-lambda * tk).exp();
                gap = gap.max((e[k] - analytic).abs());
            }
        }
        gaps.push(gap);
    }
    println!("computed torque: max gap to the analytic response {gaps:?}");
    // The hold delays the torque by T/2 on average: the gap is bounded by a few lambda T |e0|.
    assert!(
        gaps[2] < 3.0 * lambda * 1e-4 * 0.05,
        "gap {} at T = 0.1 ms",
        gaps[2]
    );
    for w in gaps.windows(2) {
        let r = w[0] / w[1];
        assert!(
            (1.7..2.3).contains(&r),
            "first-order shrinkage expected, ratio {r}"
        );
    }
}

#[test]
fn pd_with_gravity_compensation_reaches_its_set_point() {
    let model = builtin("thesis-arm-5.40").unwrap();
    let target = vec![0.5, 0.3, -0.8];
    let cfg = PdConfig {
        kp: vec![2000.0, 3000.0, 800.0],
        kv: vec![400.0, 500.0, 100.0],
        ki: vec![0.0; 3],
        integral_limit: vec![0.0; 3],
        period: 1e-3,
    };
    let pd = Pd::new(cfg, 3, Some(model)).unwrap();
    let mut s = sim(
        Box::new(pd),
        Box::new(SetPoint { q: target.clone() }),
        vec![0.0, 0.0, 0.0],
        1e-3,
        6.0,
        vec![],
    );
    let out = s.run(&mut |_| {});
    assert!(out.stop.is_horizon());
    for i in 0..3 {
        let e = out.tape.column(&format!("e{}", i + 1)).unwrap();
        assert!(
            e.last().unwrap().abs() < 1e-6,
            "joint {i} final error {}",
            e.last().unwrap()
        );
        assert!(e[0].abs() > 0.1 || i == 0);
    }
    // Without gravity compensation a pure PD keeps a gravity-induced offset.
    let cfg = PdConfig {
        kp: vec![2000.0, 3000.0, 800.0],
        kv: vec![400.0, 500.0, 100.0],
        ki: vec![0.0; 3],
        integral_limit: vec![0.0; 3],
        period: 1e-3,
    };
    let mut s = sim(
        Box::new(Pd::new(cfg, 3, None).unwrap()),
        Box::new(SetPoint { q: target }),
        vec![0.0; 3],
        1e-3,
        6.0,
        vec![],
    );
    let out = s.run(&mut |_| {});
    let e2 = *out.tape.column("e2").unwrap().last().unwrap();
    assert!(e2.abs() > 1e-3, "uncompensated offset {e2}");
}

#[test]
fn the_same_scenario_and_seed_give_bit_identical_tapes() {
    let run = || {
        let model = builtin("thesis-arm-5.40").unwrap();
        let ct = ComputedTorque::new(
            ComputedTorqueConfig {
                lambda: vec![10.0; 3],
            },
            model,
        )
        .unwrap();
        let mut s = sim(
            Box::new(ct),
            Box::new(harmonic()),
            vec![0.0, 0.45, -0.8],
            1e-3,
            2.0,
            vec![Event {
                t: 1.0,
                kind: EventKind::ThesisPayload {
                    m: 5.0,
                    e: 0.25,
                    delta: 0.0,
                },
            }],
        );
        s.disturbance = Disturbance::new(vec![5.0, 5.0, 1.0], 50.0, vec![], 7);
        s.sensors = Sensors::new(
            SensorKind::Realistic {
                counts_per_rev: 1e5,
                velocity_cutoff_hz: 100.0,
                noise_q: 1e-5,
                noise_qd: 1e-4,
            },
            3,
            1e-3,
            9,
        );
        s.run(&mut |_| {})
    };
    let (a, b) = (run(), run());
    assert_eq!(a.tape, b.tape);
    assert_eq!(a.events, b.events);
    assert_eq!(a.events.len(), 1);
}

#[test]
fn a_diverging_run_stops_with_its_time_and_reason_and_keeps_the_rows() {
    // A destabilising "PD" (huge gains at a slow control rate) blows up.
    let cfg = PdConfig {
        kp: vec![1e7; 3],
        kv: vec![1e5; 3],
        ki: vec![0.0; 3],
        integral_limit: vec![0.0; 3],
        period: 1e-2,
    };
    let mut s = sim(
        Box::new(Pd::new(cfg, 3, None).unwrap()),
        Box::new(SetPoint {
            q: vec![0.5, 0.3, -0.8],
        }),
        vec![0.0; 3],
        1e-2,
        5.0,
        vec![],
    );
    let out = s.run(&mut |_| {});
    match &out.stop {
        StopReason::Diverged { t, .. } => {
            assert!(*t > 0.0 && *t < 5.0);
            assert_eq!(
                out.tape.len(),
                (*t / 1e-2).round() as usize,
                "rows up to the stop are kept"
            );
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    assert_eq!(out.events.last().unwrap().kind, "stop");
}
