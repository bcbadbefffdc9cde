//! Issue 4: the on-line estimators and the adaptive laws, against their definitions and in
//! closed loop on the thesis arm and the PUMA 560.
#![allow(clippy::needless_range_loop)]

use sacm_core::control::{
    AccelerationSource, AdaptationSignal, AdaptiveComputedTorque, AdaptiveConfig, CompositeConfig,
    ComputedTorque, ComputedTorqueConfig, Controller, Measurement, Reference, SlotineLi,
    SlotineLiConfig, WithEstimator,
};
use sacm_core::dynamics::slotine_li_regressor::{slotine_li_torque, SlotineLiWs};
use sacm_core::estimation::{
    Bounds, BoundsMode, EnergyDiscretisation, EnergyLs, Estimator, EstimatorConfig, Forgetting,
    FrictionColumns, LsGainConfig, Parameterization, TorqueLs, Unknowns,
};
use sacm_core::model::builtin::builtin;
use sacm_core::model::{Model, Payload};
use sacm_core::sim::actuators::Actuators;
use sacm_core::sim::disturbance::Disturbance;
use sacm_core::sim::events::Event;
use sacm_core::sim::plant::Plant;
use sacm_core::sim::runner::IntegratorKind;
use sacm_core::sim::sensors::{SensorKind, Sensors};
use sacm_core::sim::trajectory::{Harmonic, Trajectory, THESIS_MULTIPLIERS};
use sacm_core::sim::{SimConfig, Simulation, StopReason};

const PERIOD: f64 = 1e-3;

fn thesis_trajectory(omega: f64) -> Box<dyn Trajectory> {
    Box::new(
        Harmonic::new(
            vec![0.0, 0.4, -0.9],
            vec![0.4, 0.2, 0.3],
            vec![0.0, 1.0, 0.5],
            omega,
            THESIS_MULTIPLIERS.to_vec(),
        )
        .unwrap(),
    )
}

fn puma_trajectory(omega: f64) -> Box<dyn Trajectory> {
    Box::new(
        Harmonic::new(
            vec![0.2, 0.6, -0.4, 0.3, 0.5, -0.2],
            vec![0.3, 0.2, 0.25, 0.4, 0.3, 0.4],
            vec![0.0, 1.0, 0.5, 2.0, 0.3, 1.5],
            omega,
            vec![
                [5.0, 3.0],
                [4.0, 2.0],
                [3.0, 1.0],
                [6.0, 2.5],
                [5.5, 1.5],
                [4.5, 3.5],
            ],
        )
        .unwrap(),
    )
}

fn simulation(
    plant: Model,
    controller: Box<dyn Controller>,
    mut trajectory: Box<dyn Trajectory>,
    duration: f64,
    acceleration: bool,
    events: Vec<Event>,
    period: f64,
) -> Simulation {
    let n = plant.dof();
    let mut q0 = vec![0.0; n];
    let mut qd0 = vec![0.0; n];
    let mut qdd0 = vec![0.0; n];
    trajectory.eval(0.0, &mut q0, &mut qd0, &mut qdd0).unwrap();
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
        trajectory,
        sensors: Sensors::new(SensorKind::Ideal { acceleration }, n, period, 1),
        actuators: Actuators::new(n, None),
        disturbance: Disturbance::none(n),
        faults: sacm_core::sim::faults::Faults::none(n),
        events,
        q0,
        qd0,
    }
}

/// The plant with its friction removed (the rigid-body identities are exact without it).
fn frictionless(mut m: Model) -> Model {
    for j in 0..m.dof() {
        m.set_friction(j, Default::default()).unwrap();
    }
    m
}

/// An a priori model of the thesis arm: the last link carries a different payload (40 % less
/// mass, farther out, misaligned), as when the model is left at the old payload.
fn wrong_model(plant: &Model) -> Model {
    prior_payload(plant, 9.0, 0.3, 0.1)
}

/// The thesis arm with its last link a point mass `m` at `e`, misaligned by `delta`.
fn prior_payload(plant: &Model, m: f64, e: f64, delta: f64) -> Model {
    let mut model = plant.clone();
    let last = model.dof() - 1;
    model
        .set_body_inertia(last, Payload::thesis("prior", last, m, e, delta).inertia)
        .unwrap();
    model
}

/// Physically motivated bounds on the thesis arm's last body (projection).
fn thesis_bounds(par: &Parameterization, mode: BoundsMode) -> Bounds {
    let entries: Vec<(String, f64, f64)> = par
        .names()
        .iter()
        .map(|n| {
            let (lo, hi) = match n.rsplit('.').next().unwrap() {
                "m" => (1.0, 60.0),
                "mc_x" | "mc_y" | "mc_z" => (-30.0, 30.0),
                "I_xx" | "I_yy" | "I_zz" => (0.0, 20.0),
                _ => (-10.0, 10.0),
            };
            (n.clone(), lo, hi)
        })
        .collect();
    Bounds::named(par.names(), &entries, mode).unwrap()
}

fn relative_error(est: &[f64], truth: &[f64]) -> f64 {
    let num: f64 = est.iter().zip(truth).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = truth.iter().map(|b| b * b).sum();
    (num / den).sqrt()
}

fn est_config(filter: f64, gamma0: f64, rate: f64, k0: f64, period: f64) -> EstimatorConfig {
    EstimatorConfig {
        filter_bandwidth: filter,
        gain: LsGainConfig {
            initial: gamma0,
            forgetting: Forgetting::BoundedGain { rate, max_norm: k0 },
        },
        period,
        bounds: Bounds::unbounded(0),
        gate: None,
    }
}

fn with_bounds(mut c: EstimatorConfig, p: usize) -> EstimatorConfig {
    c.bounds = Bounds::unbounded(p);
    c
}

/// The energy (exact increments) or torque estimator starting from `prior`.
fn estimator(
    kind: &str,
    cfg: EstimatorConfig,
    par: &Parameterization,
    prior: &Model,
) -> Box<dyn Estimator> {
    if kind == "energy" {
        Box::new(
            EnergyLs::new(
                cfg,
                EnergyDiscretisation::Increments,
                par.clone(),
                prior.clone(),
            )
            .unwrap(),
        )
    } else {
        Box::new(TorqueLs::new(cfg, par.clone(), prior.clone()).unwrap())
    }
}

/// Computed torque with the exact model (lambda = 10) and an estimator beside it.
fn exact_ct_with(plant: &Model, estimator: Box<dyn Estimator>) -> WithEstimator {
    let n = plant.dof();
    let ct = ComputedTorque::new(
        ComputedTorqueConfig {
            lambda: vec![10.0; n],
        },
        plant.clone(),
    )
    .unwrap();
    WithEstimator::new(Box::new(ct), estimator, n)
}

/// Exact-model computed torque + an estimator, on a persistently exciting path.
/// The plant's true values of the estimate at the end of the run (events included): the
/// last row of the tape's `true_*` columns (the run restores the plant's parameters).
fn final_truth(out: &sacm_core::sim::RunOutput, par: &Parameterization) -> Vec<f64> {
    par.names()
        .iter()
        .map(|n| {
            *out.tape
                .column(&format!("true_{n}"))
                .unwrap()
                .last()
                .unwrap()
        })
        .collect()
}

fn identify(
    plant: Model,
    par: &Parameterization,
    estimator: Box<dyn Estimator>,
    trajectory: Box<dyn Trajectory>,
    duration: f64,
    period: f64,
) -> (Vec<f64>, Vec<f64>, Box<dyn Controller>) {
    let ctl = exact_ct_with(&plant, estimator);
    let mut sim = simulation(
        plant.clone(),
        Box::new(ctl),
        trajectory,
        duration,
        false,
        vec![],
        period,
    );
    let out = sim.run(&mut |_| {});
    assert!(matches!(out.stop, StopReason::Horizon), "{:?}", out.stop);
    let truth = final_truth(&out, par);
    let est = sim.controller.estimate().unwrap().to_vec();
    (est, truth, sim.controller)
}

#[test]
fn energy_estimator_identifies_the_thesis_arm_payload_body() {
    let plant = frictionless(builtin("thesis-arm-5.40").unwrap());
    let par =
        Parameterization::new(&plant, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    let prior = wrong_model(&plant);
    let cfg = with_bounds(est_config(20.0, 1e4, 0.5, 1e6, PERIOD), par.count());
    let est = EnergyLs::new(cfg, EnergyDiscretisation::Increments, par.clone(), prior).unwrap();
    let (est, truth, _) = identify(
        plant,
        &par,
        Box::new(est),
        thesis_trajectory(1.0),
        20.0,
        PERIOD,
    );
    let err = relative_error(&est, &truth);
    println!(
        "energy LS (increments), last body, {} base params: rel. error {err:.3e}",
        par.count()
    );
    assert!(
        err < 1e-6,
        "relative error {err:e}\nest {est:?}\ntruth {truth:?}"
    );
}

/// The torque model's integral of `Y_r pi` is trapezoidal, so its equation error, and the
/// estimate's bias, fall as `h^2`: measured here, with the error at the finest period.
#[test]
fn torque_estimator_converges_at_second_order_in_the_period() {
    let plant = frictionless(builtin("thesis-arm-5.40").unwrap());
    let par =
        Parameterization::new(&plant, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    let prior = wrong_model(&plant);
    let mut errs = vec![];
    for h in [1e-3, 5e-4, 2.5e-4] {
        let cfg = with_bounds(est_config(20.0, 1e4, 0.5, 1e6, h), par.count());
        let est = TorqueLs::new(cfg, par.clone(), prior.clone()).unwrap();
        let (est, truth, _) = identify(
            plant.clone(),
            &par,
            Box::new(est),
            thesis_trajectory(1.0),
            20.0,
            h,
        );
        errs.push(relative_error(&est, &truth));
    }
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("torque LS relative errors at h = 1, 0.5, 0.25 ms: {errs:?}, orders {orders:?}");
    for o in &orders {
        assert!(*o > 1.8, "order {o}");
    }
    assert!(errs[2] < 1e-6, "{errs:?}");
}

// ---------------------------------------------------------------------------------------
// Adaptive laws.

fn adaptive(
    model: Model,
    par: Parameterization,
    signal: AdaptationSignal,
    gamma: f64,
    acceleration: AccelerationSource,
    adapt_every: usize,
) -> AdaptiveComputedTorque {
    let n = model.dof();
    let p = par.count();
    AdaptiveComputedTorque::new(
        AdaptiveConfig {
            lambda: vec![10.0; n],
            signal,
            gamma: vec![gamma; p],
            acceleration,
            period: PERIOD,
            adapt_every,
            bounds: thesis_bounds(&par, BoundsMode::Project),
        },
        par,
        model,
    )
    .unwrap()
}

fn slotine_li(model: Model, par: Parameterization, gamma: f64, composite: bool) -> SlotineLi {
    let n = model.dof();
    let p = par.count();
    SlotineLi::new(
        SlotineLiConfig {
            lambda: vec![10.0; n],
            kd: vec![100.0; n],
            gamma: vec![gamma; p],
            period: PERIOD,
            adapt_every: 1,
            bounds: thesis_bounds(&par, BoundsMode::Project),
            composite: composite.then(|| CompositeConfig {
                estimator: with_bounds(est_config(20.0, gamma, 0.5, 1e6, PERIOD), p),
                weight: 1.0,
            }),
        },
        par,
        model,
    )
    .unwrap()
}

fn thesis_signal(n: usize) -> AdaptationSignal {
    AdaptationSignal::Thesis {
        p_a: vec![1.0; n],
        p_b: vec![0.01; n],
    }
}

#[test]
fn thesis_omega_equals_the_lyapunov_product() {
    // Omega = B^T (A^T P + P A) A with A = [[0, I], [-Kp, -Kv]], B = [0; I], P = diag(P_A, P_B).
    let plant = builtin("thesis-arm-5.40").unwrap();
    let par =
        Parameterization::new(&plant, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    let (lambda, pa, pb) = ([3.0, 5.0, 7.0], [0.5, 2.0, 1.5], [0.1, 0.02, 0.3]);
    let ctl = AdaptiveComputedTorque::new(
        AdaptiveConfig {
            lambda: lambda.to_vec(),
            signal: AdaptationSignal::Thesis {
                p_a: pa.to_vec(),
                p_b: pb.to_vec(),
            },
            gamma: vec![1.0; par.count()],
            acceleration: AccelerationSource::Measured,
            period: PERIOD,
            adapt_every: 1,
            bounds: Bounds::unbounded(par.count()),
        },
        par,
        plant,
    )
    .unwrap();
    let n = 3;
    let mut a = nalgebra::DMatrix::zeros(2 * n, 2 * n);
    let mut b = nalgebra::DMatrix::zeros(2 * n, n);
    let mut p = nalgebra::DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        a[(n + i, i)] = -lambda[i] * lambda[i];
        a[(n + i, n + i)] = -2.0 * lambda[i];
        b[(n + i, i)] = 1.0;
        p[(i, i)] = pa[i];
        p[(n + i, n + i)] = pb[i];
    }
    let omega = b.transpose() * (a.transpose() * &p + &p * &a) * &a;
    let (ce, ced) = ctl.signal_coefficients();
    for i in 0..n {
        for j in 0..2 * n {
            let want = if j == i {
                ce[i]
            } else if j == n + i {
                ced[i]
            } else {
                0.0
            };
            assert!(
                (omega[(i, j)] - want).abs() <= 1e-12 * omega[(i, j)].abs().max(1.0),
                "Omega[{i},{j}] = {} vs {want}",
                omega[(i, j)]
            );
        }
    }
}

/// With the exact parameters, each law's torque is its non-adaptive counterpart's.
#[test]
fn adaptive_laws_with_exact_parameters_equal_their_fixed_model_laws() {
    for name in ["thesis-arm-5.40", "puma560"] {
        let plant = builtin(name).unwrap();
        let n = plant.dof();
        let par = Parameterization::new(&plant, &Unknowns::AllBodies, FrictionColumns::default())
            .unwrap();
        // These laws estimate no friction columns, so they compensate the model's own joint
        // friction as computed torque does (`b qd + c sign(qd_d)`): their counterpart is
        // computed torque on the same model, friction included (the PUMA 560 has some).
        let mut ct = ComputedTorque::new(
            ComputedTorqueConfig {
                lambda: vec![10.0; n],
            },
            plant.clone(),
        )
        .unwrap();
        let mut laws: Vec<Box<dyn Controller>> = vec![
            Box::new(adaptive(
                plant.clone(),
                par.clone(),
                thesis_signal(n),
                1.0,
                AccelerationSource::Measured,
                1,
            )),
            Box::new(adaptive(
                plant.clone(),
                par.clone(),
                AdaptationSignal::CraigHsuSastry { psi: vec![5.0; n] },
                1.0,
                AccelerationSource::Filtered { bandwidth: 50.0 },
                1,
            )),
        ];
        let mut sl = slotine_li(plant.clone(), par.clone(), 1.0, false);
        let mut slws = SlotineLiWs::new(&plant);
        let states = sacm_core::dynamics::base_parameters::random_states(&plant, 20, 11);
        for (s, (q, qd, qdd)) in states.iter().enumerate() {
            let qr: Vec<f64> = q
                .iter()
                .map(|x| x + 0.01 * (s as f64 - 10.0) / 10.0)
                .collect();
            let r = Reference {
                q: &qr,
                qd: qdd,
                qdd: qd,
            };
            let y = Measurement {
                q,
                qd,
                qdd: Some(qdd),
                tau: None,
            };
            let mut want = vec![0.0; n];
            ct.step(0.0, &y, &r, &mut want).unwrap();
            for law in laws.iter_mut() {
                law.reset();
                let mut got = vec![0.0; n];
                law.step(0.0, &y, &r, &mut got).unwrap();
                for i in 0..n {
                    assert!(
                        (got[i] - want[i]).abs() <= 1e-9 * want[i].abs().max(1.0),
                        "{name} {}: tau{i} {} vs {}",
                        law.name(),
                        got[i],
                        want[i]
                    );
                }
            }
            // Slotine-Li: Y(q, qd, qd_r, qdd_r) pi - K_D s.
            let qd_r: Vec<f64> = (0..n).map(|i| r.qd[i] + 10.0 * (r.q[i] - q[i])).collect();
            let qdd_r: Vec<f64> = (0..n)
                .map(|i| r.qdd[i] + 10.0 * (r.qd[i] - qd[i]))
                .collect();
            let mut want = vec![0.0; n];
            slotine_li_torque(&plant, &mut slws, q, qd, &qd_r, &qdd_r, &mut want).unwrap();
            // The model's own friction on the reference velocity qd_r (dissipative on s).
            for (i, j) in plant.joints().iter().enumerate() {
                want[i] += j.friction.viscous * qd_r[i] + j.friction.coulomb * qd_r[i].signum();
                want[i] -= 100.0 * (qd[i] - qd_r[i]);
            }
            sl.reset();
            let mut got = vec![0.0; n];
            sl.step(0.0, &y, &r, &mut got).unwrap();
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() <= 1e-9 * want[i].abs().max(1.0),
                    "{name} slotine-li: tau{i} {} vs {}",
                    got[i],
                    want[i]
                );
            }
        }
    }
}

struct Run {
    early: f64,
    late: f64,
    est: Vec<f64>,
    truth: Vec<f64>,
}

/// The path's period: every multiplier is whole, so `2 pi / omega` (omega = 1 here).
const PATH_PERIOD: f64 = 2.0 * std::f64::consts::PI;

/// RMS joint error over the first and the last period of the path, and the final estimate.
fn closed_loop(
    plant: Model,
    par: &Parameterization,
    ctl: Box<dyn Controller>,
    trajectory: Box<dyn Trajectory>,
    duration: f64,
    acceleration: bool,
) -> Run {
    let n = plant.dof();
    let mut sim = simulation(
        plant,
        ctl,
        trajectory,
        duration,
        acceleration,
        vec![],
        PERIOD,
    );
    let out = sim.run(&mut |_| {});
    assert!(
        matches!(out.stop, StopReason::Horizon),
        "{}: {:?}",
        sim.controller.name(),
        out.stop
    );
    let t = out.tape.column("t").unwrap();
    let rms = |from: f64, to: f64| {
        let (mut s, mut c) = (0.0, 0usize);
        for i in 0..n {
            let e = out.tape.column(&format!("e{}", i + 1)).unwrap();
            for k in 0..t.len() {
                if t[k] >= from && t[k] <= to {
                    s += e[k] * e[k];
                    c += 1;
                }
            }
        }
        (s / c as f64).sqrt()
    };
    let (early, late) = (rms(0.0, PATH_PERIOD), rms(duration - PATH_PERIOD, duration));
    let truth = final_truth(&out, par);
    Run {
        early,
        late,
        est: sim.controller.estimate().unwrap().to_vec(),
        truth,
    }
}

/// Each law, from a wrong payload model, on a persistently exciting path without
/// disturbance: the tracking error falls to what the same law reaches with the exact model
/// and no adaptation (the zero-order-hold floor of a 1 kHz loop), measured over the same last
/// path period; with the filtered acceleration of Section 4.5 (a lagging derivative) CHS
/// only gets part of the way. The computed-torque laws start 10 % off (they are the fragile ones, see the
/// docs), Slotine-Li and composite 40 % off.
#[test]
fn adaptive_laws_drive_the_thesis_arm_tracking_error_to_the_exact_model_floor() {
    let plant = frictionless(builtin("thesis-arm-5.40").unwrap());
    let n = plant.dof();
    let par =
        Parameterization::new(&plant, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    let far = wrong_model(&plant);
    let near = prior_payload(&plant, 13.5, 0.26, 0.02);
    let chs = move || AdaptationSignal::CraigHsuSastry { psi: vec![5.0; n] };
    type Make = Box<dyn Fn(Model, bool) -> Box<dyn Controller>>;
    let (pa, pr) = (par.clone(), par.clone());
    let (pb, pc) = (par.clone(), par.clone());
    let pf = par.clone();
    let cases: Vec<(&str, Make, Model, bool, f64)> = vec![
        (
            "craig-hsu-sastry, filtered acceleration (20 Hz)",
            Box::new(move |m, adapt| {
                Box::new(adaptive(
                    m,
                    pf.clone(),
                    chs(),
                    if adapt { 0.15 } else { 0.0 },
                    AccelerationSource::Filtered {
                        bandwidth: 2.0 * std::f64::consts::PI * 20.0,
                    },
                    1,
                ))
            }),
            near.clone(),
            false,
            300.0,
        ),
        (
            "craig-hsu-sastry",
            Box::new(move |m, adapt| {
                Box::new(adaptive(
                    m,
                    pa.clone(),
                    chs(),
                    if adapt { 0.15 } else { 0.0 },
                    AccelerationSource::Measured,
                    1,
                ))
            }),
            near.clone(),
            true,
            300.0,
        ),
        (
            "thesis",
            Box::new(move |m, adapt| {
                Box::new(adaptive(
                    m,
                    pr.clone(),
                    thesis_signal(3),
                    if adapt { 0.02 } else { 0.0 },
                    AccelerationSource::Measured,
                    1,
                ))
            }),
            near.clone(),
            true,
            300.0,
        ),
        (
            "slotine-li",
            Box::new(move |m, adapt| {
                Box::new(slotine_li(
                    m,
                    pb.clone(),
                    if adapt { 20.0 } else { 0.0 },
                    false,
                ))
            }),
            far.clone(),
            false,
            60.0,
        ),
        (
            "composite",
            Box::new(move |m, adapt| {
                if adapt {
                    Box::new(slotine_li(m, pc.clone(), 1e4, true))
                } else {
                    Box::new(slotine_li(m, pc.clone(), 0.0, false))
                }
            }),
            far.clone(),
            false,
            60.0,
        ),
    ];
    for (name, make, prior, acc, dur) in cases {
        // The law with `model`, adapting or not, on the plant.
        let with = |model: &Model, adapt: bool| {
            let ctl = make(model.clone(), adapt);
            closed_loop(plant.clone(), &par, ctl, thesis_trajectory(1.0), dur, acc)
        };
        let floor = with(&plant, false);
        let fixed = with(&prior, false);
        let run = with(&prior, true);
        let perr = relative_error(&run.est, &run.truth);
        println!(
            "{name}: RMS e over the last path period: adaptive {:.3e}, exact model {:.3e}, wrong model without adaptation {:.3e}, first period {:.3e}; parameter rel. error {perr:.3e} after {dur} s",
            run.late, floor.late, fixed.late, run.early
        );
        if name.contains("filtered") {
            // The filtered derivative lags the true acceleration on this path (harmonics up
            // to 10 rad/s against a 126 rad/s filter), which biases K and so the estimate:
            // better than no adaptation, short of the floor (see docs/ADAPTATION.md).
            assert!(
                run.late < fixed.late / 3.0,
                "{name}: {} vs {}",
                run.late,
                fixed.late
            );
            assert!(
                run.late > 3.0 * floor.late,
                "{name}: the bias is gone: update the docs"
            );
        } else {
            assert!(
                run.late <= 1.5 * floor.late,
                "{name}: {} vs floor {}",
                run.late,
                floor.late
            );
        }
        assert!(
            fixed.late >= 3.0 * floor.late,
            "{name}: the wrong model is not wrong enough"
        );
    }
}

/// Bounded-gain forgetting: when the arm stops (no excitation) the gain grows only up to
/// `k0` (exponential forgetting winds up past it); and after a step change in the payload
/// the estimate follows to the new truth.
#[test]
fn bounded_gain_forgetting_stops_wind_up_and_tracks_a_step_change() {
    use sacm_core::sim::events::EventKind;
    use sacm_core::sim::trajectory::Quintic;
    let plant = frictionless(builtin("thesis-arm-5.40").unwrap());
    let par =
        Parameterization::new(&plant, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    let k0 = 1e5;
    // Rest-to-rest move over 2 s, then 8 s at rest.
    let quintic = || -> Box<dyn Trajectory> {
        Box::new(Quintic::new(vec![0.0, 0.4, -0.9], vec![0.5, 0.7, -0.4], 0.0, 2.0).unwrap())
    };
    let run = |forgetting: Forgetting| {
        let mut cfg = with_bounds(est_config(20.0, 1e3, 2.0, k0, PERIOD), par.count());
        cfg.gain.forgetting = forgetting;
        let est = EnergyLs::new(
            cfg,
            EnergyDiscretisation::Increments,
            par.clone(),
            plant.clone(),
        )
        .unwrap();
        let ctl = exact_ct_with(&plant, Box::new(est));
        let mut sim = simulation(
            plant.clone(),
            Box::new(ctl),
            quintic(),
            10.0,
            false,
            vec![],
            PERIOD,
        );
        let out = sim.run(&mut |_| {});
        assert!(matches!(out.stop, StopReason::Horizon));
        let g = out.tape.column("gain_norm").unwrap().to_vec();
        g
    };
    let bgf = run(Forgetting::BoundedGain {
        rate: 2.0,
        max_norm: k0,
    });
    let exp = run(Forgetting::Exponential { rate: 2.0 });
    let peak = bgf.iter().cloned().fold(0.0, f64::max);
    println!("at rest: ||Gamma||_F peak {peak:.4e} (k0 {k0:e}) with bounded gain; {:.4e} with exponential forgetting", exp.last().unwrap());
    assert!(peak <= k0, "{peak}");
    assert!(
        *bgf.last().unwrap() > 0.9 * k0,
        "the gain should open up at rest: {}",
        bgf.last().unwrap()
    );
    assert!(
        *exp.last().unwrap() > 10.0 * k0,
        "exponential forgetting should wind up"
    );

    // Step change: 15 -> 25 kg at t = 10 s on a persistently exciting path.
    let cfg = with_bounds(est_config(20.0, 1e3, 2.0, k0, PERIOD), par.count());
    let est = EnergyLs::new(
        cfg,
        EnergyDiscretisation::Increments,
        par.clone(),
        plant.clone(),
    )
    .unwrap();
    let ctl = exact_ct_with(&plant, Box::new(est));
    let ev = Event {
        t: 10.0,
        kind: EventKind::ThesisPayload {
            m: 25.0,
            e: 0.2,
            delta: 0.0,
        },
    };
    let mut sim = simulation(
        plant.clone(),
        Box::new(ctl),
        thesis_trajectory(1.0),
        25.0,
        false,
        vec![ev],
        PERIOD,
    );
    let out = sim.run(&mut |_| {});
    assert!(matches!(out.stop, StopReason::Horizon));
    let truth = final_truth(&out, &par);
    let est = sim.controller.estimate().unwrap();
    let err = relative_error(est, &truth);
    let m = out.tape.column("hat_link3.m").unwrap();
    let t = out.tape.column("t").unwrap();
    let settle = t
        .iter()
        .zip(m)
        .rev()
        .find(|(_, m)| (**m - 25.0).abs() > 0.25)
        .map(|(t, _)| *t)
        .unwrap();
    println!("step 15 -> 25 kg at 10 s: mass within 1 % from t = {settle:.3} s on; final rel. error {err:.3e}");
    assert!(err < 1e-6, "{err:e}");
    assert!(settle < 15.0, "{settle}");
}

/// Nothing is tied to three joints: the PUMA 560 with an unknown payload on its last link.
#[test]
fn puma560_unknown_payload_is_identified_and_tracked() {
    let mut plant = frictionless(builtin("puma560").unwrap());
    let n = plant.dof();
    let prior = plant.clone();
    plant
        .attach_payload(Payload::point_mass(
            "payload",
            n - 1,
            2.5,
            nalgebra::Vector3::new(0.02, -0.01, 0.12),
        ))
        .unwrap();
    let par =
        Parameterization::new(&prior, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    println!(
        "PUMA last body: {} base parameters {:?}",
        par.count(),
        par.names()
    );
    for kind in ["energy", "torque"] {
        let cfg = with_bounds(est_config(20.0, 1e3, 0.5, 1e8, 2.5e-4), par.count());
        let est = estimator(kind, cfg, &par, &prior);
        let (est, truth, _) =
            identify(plant.clone(), &par, est, puma_trajectory(0.5), 60.0, 2.5e-4);
        let err = relative_error(&est, &truth);
        println!("PUMA {kind} LS: rel. error {err:.3e}");
        assert!(err < 1e-6, "{kind}: {err:e}\n{est:?}\n{truth:?}");
    }
    // Slotine-Li and composite tracking from the payload-free model. K_D follows the joints'
    // inertias (link and motor armature) and the loop runs at 4 kHz; gains are scaled to the
    // parameters' sizes.
    let kd = vec![30.0, 30.0, 10.0, 1.0, 1.0, 0.5];
    let h_sl = 2.5e-4;
    let gamma: Vec<f64> = par
        .names()
        .iter()
        .map(|n| match n.rsplit('.').next().unwrap() {
            "m" => 0.5,
            "mc_x" | "mc_y" | "mc_z" => 0.02,
            _ => 1e-3,
        })
        .collect();
    let make = |model: &Model, gamma: Vec<f64>, composite: bool| {
        SlotineLi::new(
            SlotineLiConfig {
                lambda: vec![10.0; n],
                kd: kd.clone(),
                gamma,
                period: h_sl,
                adapt_every: 1,
                bounds: Bounds::unbounded(par.count()),
                composite: composite.then(|| CompositeConfig {
                    estimator: with_bounds(est_config(20.0, 0.1, 0.5, 2.0, h_sl), par.count()),
                    weight: 1.0,
                }),
            },
            par.clone(),
            model.clone(),
        )
        .unwrap()
    };
    let period = 2.0 * std::f64::consts::PI / 0.5;
    let periods = 6;
    // RMS joint error per path period, or the stop reason.
    let per_period = |ctl: Box<dyn Controller>| -> Result<Vec<f64>, StopReason> {
        let mut sim = simulation(
            plant.clone(),
            ctl,
            puma_trajectory(0.5),
            periods as f64 * period,
            false,
            vec![],
            h_sl,
        );
        let out = sim.run(&mut |_| {});
        if !matches!(out.stop, StopReason::Horizon) {
            return Err(out.stop);
        }
        let t = out.tape.column("t").unwrap();
        Ok((0..periods)
            .map(|p| {
                let (mut s, mut c) = (0.0, 0);
                for i in 0..n {
                    let e = out.tape.column(&format!("e{}", i + 1)).unwrap();
                    for k in 0..t.len() {
                        if t[k] >= p as f64 * period && t[k] < (p + 1) as f64 * period {
                            s += e[k] * e[k];
                            c += 1;
                        }
                    }
                }
                (s / c as f64).sqrt()
            })
            .collect())
    };
    let exact = per_period(Box::new(make(&plant, vec![0.0; par.count()], false))).unwrap();
    let fixed = per_period(Box::new(make(&prior, vec![0.0; par.count()], false))).unwrap();
    println!("PUMA payload-free model without adaptation: {fixed:?}; exact model: {exact:?}");
    // The motors' armature keeps the mismatched fixed-model loop stable, but the 2.5 kg it
    // does not know leaves a steady error three orders above the exact model's.
    assert!(
        fixed[periods - 1] > 1e3 * exact[periods - 1],
        "{fixed:?} vs {exact:?}"
    );
    for composite in [false, true] {
        let e = per_period(Box::new(make(&prior, gamma.clone(), composite))).unwrap();
        println!(
            "PUMA {} RMS e per path period: {e:?}",
            if composite { "composite" } else { "slotine-li" }
        );
        assert!(e[periods - 1] < 0.2 * e[0], "{e:?}");
        assert!(
            e[periods - 1] < 0.1 * fixed[periods - 1],
            "{e:?} vs {fixed:?}"
        );
    }
}

#[test]
fn bad_configuration_is_a_clear_error() {
    let plant = builtin("thesis-arm-5.40").unwrap();
    let par =
        Parameterization::new(&plant, &Unknowns::LastBody, FrictionColumns::default()).unwrap();
    let p = par.count();
    let msg = |r: Result<(), sacm_core::control::ControlError>| r.unwrap_err().to_string();
    // A body that does not exist.
    let e = Parameterization::new(
        &plant,
        &Unknowns::Bodies(vec!["link9".into()]),
        FrictionColumns::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link9") && e.contains("link3"), "{e}");
    // Non-positive filter bandwidth, k0 <= 0, gamma0 > k0.
    for (cfg, field) in [
        (est_config(0.0, 1.0, 1.0, 10.0, PERIOD), "filter"),
        (est_config(20.0, 1.0, 1.0, -1.0, PERIOD), "k0"),
        (est_config(20.0, 1.0, -1.0, 10.0, PERIOD), "lambda0"),
        (est_config(20.0, 100.0, 1.0, 10.0, PERIOD), "gamma0"),
    ] {
        let e = msg(EnergyLs::new(
            with_bounds(cfg, p),
            EnergyDiscretisation::Increments,
            par.clone(),
            plant.clone(),
        )
        .map(|_| ()));
        assert!(e.contains(field), "{field}: {e}");
    }
    // Non-positive gains.
    let mut cfg = AdaptiveConfig {
        lambda: vec![10.0, -1.0, 10.0],
        signal: thesis_signal(3),
        gamma: vec![1.0; p],
        acceleration: AccelerationSource::Measured,
        period: PERIOD,
        adapt_every: 1,
        bounds: Bounds::unbounded(p),
    };
    let e = msg(AdaptiveComputedTorque::new(cfg.clone(), par.clone(), plant.clone()).map(|_| ()));
    assert!(e.contains("lambda[1]") && e.contains("-1"), "{e}");
    cfg.lambda = vec![10.0; 3];
    cfg.signal = AdaptationSignal::CraigHsuSastry {
        psi: vec![5.0, 25.0, 5.0],
    };
    let e = msg(AdaptiveComputedTorque::new(cfg.clone(), par.clone(), plant.clone()).map(|_| ()));
    assert!(e.contains("psi[1]") && e.contains("< 2 lambda"), "{e}");
    cfg.signal = thesis_signal(3);
    cfg.gamma[0] = -2.0;
    let e = msg(AdaptiveComputedTorque::new(cfg.clone(), par.clone(), plant.clone()).map(|_| ()));
    assert!(e.contains("gamma[0]"), "{e}");
    cfg.gamma[0] = 1.0;
    cfg.adapt_every = 0;
    let e = msg(AdaptiveComputedTorque::new(cfg.clone(), par.clone(), plant.clone()).map(|_| ()));
    assert!(e.contains("adapt_every"), "{e}");
    // Bounds with lower > upper.
    let e = Bounds::named(
        par.names(),
        &[("link3.m".into(), 5.0, 1.0)],
        BoundsMode::Project,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link3.m") && e.contains("lower <= upper"), "{e}");
    // Measured acceleration without an accelerometer: the step says so.
    cfg.adapt_every = 1;
    let mut ctl = AdaptiveComputedTorque::new(cfg, par.clone(), plant.clone()).unwrap();
    let (q, z) = ([0.1, 0.5, -0.9], [0.0; 3]);
    let y = Measurement {
        q: &q,
        qd: &z,
        qdd: None,
        tau: None,
    };
    let r = Reference {
        q: &q,
        qd: &z,
        qdd: &z,
    };
    let mut tau = [0.0; 3];
    let e = ctl.step(0.0, &y, &r, &mut tau).unwrap_err().to_string();
    assert!(e.contains("acceleration"), "{e}");
}

/// A subset of one body's parameters: the thesis's planar point-mass payload (m, first
/// moments in the plane, the planar second moments and I_zz), the rest of link 3 known.
#[test]
fn a_subset_of_a_bodys_parameters_is_identified() {
    let plant = frictionless(builtin("thesis-arm-5.40").unwrap());
    let names: Vec<String> = ["m", "mc_x", "mc_y", "I_xx", "I_xy", "I_yy", "I_zz"]
        .iter()
        .map(|p| format!("link3.{p}"))
        .collect();
    let par = Parameterization::new(
        &plant,
        &Unknowns::Bodies(names.clone()),
        FrictionColumns::default(),
    )
    .unwrap();
    assert_eq!(par.names(), &names[..], "all seven are identifiable");
    let prior = wrong_model(&plant);
    for kind in ["energy", "torque"] {
        let cfg = with_bounds(est_config(20.0, 1e4, 0.5, 1e6, 2.5e-4), par.count());
        let est = estimator(kind, cfg, &par, &prior);
        let (est, truth, _) = identify(
            plant.clone(),
            &par,
            est,
            thesis_trajectory(1.0),
            20.0,
            2.5e-4,
        );
        let err = relative_error(&est, &truth);
        println!("{kind} LS, 7 of link 3's parameters: rel. error {err:.3e}");
        assert!(err < 1e-6, "{kind}: {err:e}");
    }
    let e = Parameterization::new(
        &plant,
        &Unknowns::Bodies(vec!["link3.mass".into()]),
        FrictionColumns::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link3.mass") && e.contains("mc_x"), "{e}");
}
