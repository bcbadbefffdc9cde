//! A counting global allocator proves the hot functions allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::DMatrix;
use sacm_core::dynamics::*;
use sacm_core::model::builtin::builtin;

struct Counting;
/// All allocations, and this thread's (tests run in parallel threads).
static ALL: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static MINE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn count() {
    ALL.fetch_add(1, Ordering::Relaxed);
    MINE.with(|c| c.set(c.get() + 1));
}

/// Allocations made by the calling thread so far.
fn allocs() -> usize {
    MINE.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn dynamics_hot_functions_do_not_allocate() {
    let model = builtin("puma560").unwrap();
    let n = model.dof();
    let mut ws = Workspace::new(&model);
    let (q, qd, qdd) = (vec![0.1; n], vec![0.2; n], vec![0.3; n]);
    let mut tau = vec![0.0; n];
    let mut out = vec![0.0; n];
    let (mut m, mut c, mut y, mut j) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, 10 * n),
        DMatrix::zeros(6, n),
    );
    let (mut hk, mut hp) = (vec![0.0; 10 * n], vec![0.0; 10 * n]);
    let tip = model.tip_frame();
    let before = allocs();
    for _ in 0..10 {
        rnea(&model, &mut ws.rnea, &q, &qd, &qdd, &mut tau).unwrap();
        nonlinear_effects(&model, &mut ws.rnea, &q, &qd, &mut out).unwrap();
        gravity_torque(&model, &mut ws.rnea, &q, &mut out).unwrap();
        crba(&model, &mut ws.crba, &q, &mut m).unwrap();
        aba(&model, &mut ws.aba, &q, &qd, &tau, &mut out).unwrap();
        coriolis_matrix(&model, &mut ws.coriolis, &q, &qd, &mut c).unwrap();
        joint_torque_regressor(&model, &mut ws.regressor, &q, &qd, &qdd, &mut y).unwrap();
        energy_regressor(
            &model,
            &mut ws.kinematics,
            &mut ws.rnea,
            &q,
            &qd,
            &mut hk,
            &mut hp,
        )
        .unwrap();
        let _ = kinetic_energy(&model, &mut ws.rnea, &q, &qd).unwrap();
        let _ = potential_energy(&model, &mut ws.kinematics, &q).unwrap();
        forward_kinematics(&model, &mut ws.kinematics, &q).unwrap();
        frame_jacobian(&model, &ws.kinematics, tip, &mut j).unwrap();
        let _ = frame_pose(&model, &ws.kinematics, tip);
    }
    let after = allocs();
    assert_eq!(after - before, 0, "allocations in hot functions");
    // The batched calls, with a tail of three states.
    let mut bws = BatchWs::new(&model);
    let k = 7;
    let (bq, bqd, bqdd) = (vec![0.1; k * n], vec![0.2; k * n], vec![0.3; k * n]);
    let (mut btau, mut bout, mut by) = (
        vec![0.0; k * n],
        vec![0.0; k * n],
        vec![0.0; k * n * 10 * n],
    );
    let before_batch = allocs();
    rnea_batch(&model, &mut bws, &bq, &bqd, &bqdd, &mut btau).unwrap();
    aba_batch(&model, &mut bws, &bq, &bqd, &btau, &mut bout).unwrap();
    regressor_batch(&model, &mut bws, &bq, &bqd, &bqdd, &mut by).unwrap();
    assert_eq!(
        allocs() - before_batch,
        0,
        "allocations in the batched calls"
    );
    // The counter works: an allocation is seen.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocs() > after);
    drop(v);
}

#[test]
fn controller_steps_do_not_allocate() {
    use sacm_core::control::{
        ComputedTorque, ComputedTorqueConfig, Controller, Measurement, Pd, PdConfig, Reference,
    };
    let model = builtin("thesis-arm").unwrap();
    let mut ct = ComputedTorque::new(
        ComputedTorqueConfig {
            lambda: vec![10.0; 3],
        },
        model.clone(),
    )
    .unwrap();
    let cfg = PdConfig {
        kp: vec![100.0; 3],
        kv: vec![20.0; 3],
        ki: vec![5.0; 3],
        integral_limit: vec![10.0; 3],
        period: 1e-3,
    };
    let mut pd = Pd::new(cfg, 3, Some(model)).unwrap();
    let (q, qd, qr, qdr, qddr) = (
        [0.1, 0.4, -0.8],
        [0.2, 0.1, -0.3],
        [0.12, 0.41, -0.79],
        [0.0; 3],
        [1.0; 3],
    );
    let y = Measurement {
        q: &q,
        qd: &qd,
        qdd: None,
        tau: None,
    };
    let r = Reference {
        q: &qr,
        qd: &qdr,
        qdd: &qddr,
    };
    let mut tau = [0.0; 3];
    let mut view = vec![0.0; pd.view_columns().len()];
    // A mass drift is applied to the plant every control step while it lasts.
    let mut plant = builtin("thesis-arm").unwrap();
    let drift = sacm_core::sim::events::Drift {
        t0: 0.0,
        body: 2,
        start: *plant.own_inertia(2),
        rate: -0.5,
        until: 1.0,
    };
    let before = allocs();
    for k in 0..100 {
        ct.step(k as f64 * 1e-3, &y, &r, &mut tau).unwrap();
        pd.step(k as f64 * 1e-3, &y, &r, &mut tau).unwrap();
        pd.view(&mut view);
        drift.apply(&mut plant, k as f64 * 1e-3).unwrap();
    }
    assert_eq!(allocs() - before, 0, "allocations in a control step");
}

/// Issue 4: a control step of every adaptive law and an update of each estimator, on the
/// thesis arm and on the 6-dof PUMA with every body estimated.
#[test]
fn adaptive_steps_and_estimator_updates_do_not_allocate() {
    use sacm_core::control::*;
    use sacm_core::estimation::*;
    for (name, unknowns) in [
        ("thesis-arm-5.40", Unknowns::LastBody),
        ("puma560", Unknowns::AllBodies),
    ] {
        let model = builtin(name).unwrap();
        let n = model.dof();
        let friction = FrictionColumns {
            viscous: true,
            coulomb: true,
        };
        let par = Parameterization::new(&model, &unknowns, friction).unwrap();
        let p = par.count();
        let est_cfg = EstimatorConfig {
            filter_bandwidth: 20.0,
            gain: LsGainConfig {
                initial: 1.0,
                forgetting: Forgetting::BoundedGain {
                    rate: 1.0,
                    max_norm: 1e6,
                },
            },
            period: 1e-3,
            bounds: Bounds::unbounded(p),
            gate: Some(GateConfig {
                false_refusal: 1e-3,
                level_time: 0.05,
                persistence: 0.02,
                correlation_time: 0.02,
                relative_floor: 0.0,
            }),
        };
        let adaptive = |signal: AdaptationSignal, acceleration: AccelerationSource, every| {
            AdaptiveComputedTorque::new(
                AdaptiveConfig {
                    lambda: vec![10.0; n],
                    signal,
                    gamma: vec![0.1; p],
                    acceleration,
                    period: 1e-3,
                    adapt_every: every,
                    bounds: Bounds::unbounded(p),
                },
                par.clone(),
                model.clone(),
            )
            .unwrap()
        };
        let sl = |composite: bool| {
            SlotineLi::new(
                SlotineLiConfig {
                    lambda: vec![10.0; n],
                    kd: vec![10.0; n],
                    gamma: vec![0.1; p],
                    period: 1e-3,
                    adapt_every: 1,
                    bounds: Bounds::unbounded(p),
                    composite: composite.then(|| CompositeConfig {
                        estimator: est_cfg.clone(),
                        weight: 1.0,
                    }),
                },
                par.clone(),
                model.clone(),
            )
            .unwrap()
        };
        let pd = Pd::new(
            PdConfig {
                kp: vec![100.0; n],
                kv: vec![20.0; n],
                ki: vec![0.0; n],
                integral_limit: vec![0.0; n],
                period: 1e-3,
            },
            n,
            None,
        )
        .unwrap();
        let energy = EnergyLs::new(
            est_cfg.clone(),
            EnergyDiscretisation::Increments,
            par.clone(),
            model.clone(),
        )
        .unwrap();
        let thesis_energy = EnergyLs::new(
            est_cfg.clone(),
            EnergyDiscretisation::Thesis,
            par.clone(),
            model.clone(),
        )
        .unwrap();
        let torque = TorqueLs::new(est_cfg.clone(), par.clone(), model.clone()).unwrap();
        let mut controllers: Vec<Box<dyn Controller>> = vec![
            Box::new(adaptive(
                AdaptationSignal::Thesis {
                    p_a: vec![1.0; n],
                    p_b: vec![0.01; n],
                },
                AccelerationSource::Measured,
                1,
            )),
            Box::new(adaptive(
                AdaptationSignal::CraigHsuSastry { psi: vec![5.0; n] },
                AccelerationSource::Filtered { bandwidth: 50.0 },
                3,
            )),
            Box::new(sl(false)),
            Box::new(sl(true)),
            Box::new(WithEstimator::new(Box::new(pd), Box::new(energy), n)),
        ];
        let mut estimators: Vec<Box<dyn Estimator>> =
            vec![Box::new(thesis_energy), Box::new(torque)];
        let mut views: Vec<Vec<f64>> = controllers
            .iter()
            .map(|c| vec![0.0; c.view_columns().len()])
            .collect();
        let (mut q, mut qd, qdd) = (vec![0.1; n], vec![0.2; n], vec![0.3; n]);
        let (qr, qdr, qddr) = (vec![0.12; n], vec![0.1; n], vec![1.0; n]);
        let mut tau = vec![0.0; n];
        let applied = vec![0.5; n];
        // Warm up (first samples form no equation), then count.
        let mut before = 0;
        for k in 0..50 {
            if k == 5 {
                before = allocs();
            }
            for i in 0..n {
                q[i] += 1e-3 * qd[i];
                qd[i] += 1e-3 * qdd[i];
            }
            let y = Measurement {
                q: &q,
                qd: &qd,
                qdd: Some(&qdd),
                tau: Some(&applied),
            };
            let r = Reference {
                q: &qr,
                qd: &qdr,
                qdd: &qddr,
            };
            for (c, v) in controllers.iter_mut().zip(views.iter_mut()) {
                c.step(k as f64 * 1e-3, &y, &r, &mut tau).unwrap();
                c.view(v);
                let _ = c.poll_event();
            }
            for e in estimators.iter_mut() {
                e.update(&y, &applied).unwrap();
            }
        }
        assert_eq!(
            allocs() - before,
            0,
            "{name}: allocations in adaptive steps"
        );
    }
}

// -----------------------------------------------------------------------------------------
// Every controller built from the core's configurations, in closed loop through its modes,
// with its error path (a wrong slice length) and its reset; the estimators' updates and the
// trajectories' evaluations directly.

use std::f64::consts::{FRAC_PI_3, FRAC_PI_6};

use nalgebra::Vector3;
use sacm_core::config::{
    build_controller, build_estimator, build_supervisor, payload_inertia, AccelerationChoice,
    AdaptiveSpec, BoundSpec, BuildContext, ComputedTorqueSpec, ControllerModelSpec, ControllerSpec,
    CriterionKind, EstimatorKind, EstimatorSpec, ForgettingKind, FrictionChoice, GainByUnit,
    GainSpec, LawKind, PayloadSpec, PdControllerSpec, PdSpec, SupervisorSpec,
};
use sacm_core::control::{
    ControlError, Controller, DetectionSignal, HandBack, Measurement, Mode, Reference,
};
use sacm_core::dynamics::thesis_kinematics::ThesisGeometry;
use sacm_core::estimation::{BoundsMode, EnergyDiscretisation, Estimator};
use sacm_core::sim::integrator::Rk4;
use sacm_core::sim::plant::Plant;
use sacm_core::sim::trajectory::{
    CartesianPath, CartesianShape, Harmonic, Quintic, SetPoint, Trajectory, THESIS_MULTIPLIERS,
};
use sacm_core::Model;

const PERIOD: f64 = 1e-3;

/// Allocations made by the calling thread while `f` runs.
fn counting<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = allocs();
    let r = f();
    (r, allocs() - before)
}

fn payload(m: f64, e: f64) -> PayloadSpec {
    PayloadSpec { m, e, delta: 0.0 }
}

/// The thesis arm (set 5.40) carrying `p`.
fn arm_with(p: &PayloadSpec) -> Model {
    let mut m = builtin("thesis-arm-5.40").unwrap();
    let inertia = payload_inertia(&m, p);
    m.set_body_inertia(2, inertia).unwrap();
    m
}

/// The plant the controllers are built for: 15 kg at 0.25 m (they believe 10 kg).
fn plant_model() -> Model {
    arm_with(&payload(15.0, 0.25))
}

fn believed() -> ControllerModelSpec {
    ControllerModelSpec {
        payload: Some(payload(10.0, 0.25)),
        scale: None,
    }
}

fn ctx(q0: &[f64]) -> BuildContext<'_> {
    BuildContext {
        period: PERIOD,
        q0,
        acceleration_measured: true,
        path: &[],
    }
}

/// Eq. 4.80 on the thesis arm (omega 0.9 rad/s, the switching cycle's reference).
fn harmonic() -> Harmonic {
    Harmonic::new(
        vec![0.0, 0.4, -0.9],
        vec![0.2, 0.15, 0.3],
        vec![0.0, FRAC_PI_3, FRAC_PI_6],
        0.9,
        THESIS_MULTIPLIERS.to_vec(),
    )
    .unwrap()
}

fn q0() -> [f64; 3] {
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    harmonic().eval(0.0, &mut q, &mut qd, &mut qdd).unwrap();
    q
}

/// The closed loop: the plant of [`plant_model`], whose payload becomes 25 kg at 0.2 m at
/// `change_at`, follows [`harmonic`] under `c` (RK4 at the control period, measured
/// accelerations and applied torques). Returns the allocations inside `c.step` and `c.view`
/// over `steps` periods, counted from the first step. After each step `after` sees the
/// controller, the step index, the measurement, the reference and the torque; events are
/// polled (formatting them allocates, outside the step, by design).
fn closed_loop(
    c: &mut dyn Controller,
    steps: usize,
    change_at: f64,
    mut after: impl FnMut(&mut dyn Controller, usize, &Measurement, &Reference, &[f64]),
) -> usize {
    let mut plant = Plant::new(plant_model());
    let grasp = payload_inertia(&plant.model, &payload(25.0, 0.2));
    let change = (change_at / PERIOD).round() as usize;
    let mut traj = harmonic();
    let mut rk4 = Rk4::new(6);
    let (mut rq, mut rqd, mut rqdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    traj.eval(0.0, &mut rq, &mut rqd, &mut rqdd).unwrap();
    let mut x = [rq[0], rq[1], rq[2], rqd[0], rqd[1], rqd[2]];
    let (mut qdd, mut tau, mut applied) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let mut view = vec![0.0; c.view_columns().len()];
    let mut counted = 0;
    for k in 0..steps {
        let t = k as f64 * PERIOD;
        if k == change {
            plant.model.set_body_inertia(2, grasp).unwrap();
        }
        traj.eval(t, &mut rq, &mut rqd, &mut rqdd).unwrap();
        let (q, qd) = x.split_at(3);
        plant.acceleration(q, qd, &mut qdd).unwrap();
        let y = Measurement {
            q,
            qd,
            qdd: Some(&qdd),
            tau: (k > 0).then_some(&applied[..]),
        };
        let r = Reference {
            q: &rq,
            qd: &rqd,
            qdd: &rqdd,
        };
        let ((), n) = counting(|| {
            c.step(t, &y, &r, &mut tau).unwrap();
            c.view(&mut view);
        });
        counted += n;
        after(&mut *c, k, &y, &r, &tau);
        while c.poll_event().is_some() {}
        applied = tau;
        plant.tau.copy_from_slice(&tau);
        rk4.step(&mut plant, t, &mut x, PERIOD).unwrap();
        assert!(x.iter().all(|v| v.is_finite()), "diverged at t = {t}");
    }
    counted
}

/// A step with each slice one entry short and one entry long: `ControlError::Length` naming
/// it, and no allocation. Returns the allocations counted.
fn wrong_lengths(
    c: &mut dyn Controller,
    label: &str,
    t: f64,
    y: &Measurement,
    r: &Reference,
) -> usize {
    let (short, long) = ([0.0; 2], [0.0; 4]);
    let mut counted = 0;
    for bad in [&short[..], &long[..]] {
        for what in [
            "measurement.q",
            "measurement.qd",
            "measurement.qdd",
            "measurement.tau",
            "reference.q",
            "reference.qd",
            "reference.qdd",
            "tau",
        ] {
            let (mut yb, mut rb) = (*y, *r);
            let mut out = [0.0; 4];
            let mut n_out = 3;
            match what {
                "measurement.q" => yb.q = bad,
                "measurement.qd" => yb.qd = bad,
                "measurement.qdd" => yb.qdd = Some(bad),
                "measurement.tau" => yb.tau = Some(bad),
                "reference.q" => rb.q = bad,
                "reference.qd" => rb.qd = bad,
                "reference.qdd" => rb.qdd = bad,
                _ => n_out = bad.len(),
            }
            let (res, n) = counting(|| c.step(t, &yb, &rb, &mut out[..n_out]));
            counted += n;
            match res {
                Err(ControlError::Length {
                    what: w,
                    len,
                    expected,
                }) => assert_eq!(
                    (w, len, expected),
                    (what, bad.len(), 3),
                    "{label}: a wrong {what} length"
                ),
                other => panic!("{label}: a {}-entry {what} gave {other:?}", bad.len()),
            }
        }
    }
    counted
}

fn estimator(kind: EstimatorKind) -> EstimatorSpec {
    EstimatorSpec {
        kind,
        gamma0: GainSpec::Scalar(100.0),
        ..Default::default()
    }
}

fn adaptive(law: LawKind) -> AdaptiveSpec {
    AdaptiveSpec {
        law,
        lambda: vec![10.0; 3],
        gamma: GainSpec::ByUnit(GainByUnit {
            kg: 0.5,
            kg_m: 0.1,
            kg_m2: 0.02,
            friction: Some(0.5),
        }),
        model: believed(),
        ..Default::default()
    }
}

/// A bound on the payload's mass the estimate runs into (the plant carries 15 kg, later 25).
fn tight_mass_bound() -> Vec<BoundSpec> {
    vec![BoundSpec {
        param: "link3.m".into(),
        lower: 9.0,
        upper: 12.0,
    }]
}

/// Every controller kind, estimator kind, adaptive law and acceleration source, with the
/// friction columns, slow adaptation and bounds in either mode (a mass bound the estimate
/// runs into in most of these runs: the printed counters show where they acted).
fn every_controller() -> Vec<(String, ControllerSpec)> {
    let pd = PdControllerSpec {
        kp: vec![1e5, 1e5, 2e4],
        kv: vec![1000.0, 1000.0, 150.0],
        ki: Some(vec![100.0; 3]),
        integral_limit: Some(vec![50.0; 3]),
        gravity_compensation: true,
        model: believed(),
        estimator: None,
    };
    let ct = ComputedTorqueSpec {
        lambda: vec![10.0; 3],
        model: believed(),
        estimator: None,
    };
    let mut out: Vec<(String, ControllerSpec)> = vec![
        ("pd".into(), ControllerSpec::Pd(pd.clone())),
        (
            "pd (no gravity compensation, no integral)".into(),
            ControllerSpec::Pd(PdControllerSpec {
                ki: None,
                integral_limit: None,
                gravity_compensation: false,
                ..pd.clone()
            }),
        ),
        (
            "computed-torque".into(),
            ControllerSpec::ComputedTorque(ct.clone()),
        ),
    ];
    let estimators = [
        ("torque", estimator(EstimatorKind::Torque)),
        ("energy", estimator(EstimatorKind::Energy)),
        (
            "energy thesis, friction viscous+coulomb, reset bounds",
            EstimatorSpec {
                discretisation: EnergyDiscretisation::Thesis,
                friction: FrictionChoice::ViscousCoulomb,
                bounds_mode: BoundsMode::Reset,
                bounds: tight_mass_bound(),
                ..estimator(EstimatorKind::Energy)
            },
        ),
        (
            "torque, friction viscous, exponential forgetting, projected bounds",
            EstimatorSpec {
                friction: FrictionChoice::Viscous,
                forgetting: ForgettingKind::Exponential,
                bounds: tight_mass_bound(),
                ..estimator(EstimatorKind::Torque)
            },
        ),
        (
            "torque, no friction, no forgetting",
            EstimatorSpec {
                friction: FrictionChoice::None,
                forgetting: ForgettingKind::None,
                ..estimator(EstimatorKind::Torque)
            },
        ),
    ];
    for (e, spec) in &estimators {
        out.push((
            format!("pd + {e}"),
            ControllerSpec::Pd(PdControllerSpec {
                estimator: Some(spec.clone()),
                ..pd.clone()
            }),
        ));
        out.push((
            format!("computed-torque + {e}"),
            ControllerSpec::ComputedTorque(ComputedTorqueSpec {
                estimator: Some(spec.clone()),
                ..ct.clone()
            }),
        ));
    }
    for law in [
        LawKind::Thesis,
        LawKind::CraigHsuSastry,
        LawKind::SlotineLi,
        LawKind::Composite,
    ] {
        out.push((
            format!("{law:?}"),
            ControllerSpec::Adaptive(Box::new(adaptive(law))),
        ));
        out.push((
            format!("{law:?}, viscous+coulomb, every 3 periods, reset bounds"),
            ControllerSpec::Adaptive(Box::new(AdaptiveSpec {
                friction: FrictionChoice::ViscousCoulomb,
                adapt_every: 3,
                bounds_mode: BoundsMode::Reset,
                bounds: tight_mass_bound(),
                ..adaptive(law)
            })),
        ));
        out.push((
            format!("{law:?}, coulomb, all bodies, projected bounds"),
            ControllerSpec::Adaptive(Box::new(AdaptiveSpec {
                friction: FrictionChoice::Coulomb,
                estimate: sacm_core::config::EstimateSpec::Named("all".into()),
                bounds: tight_mass_bound(),
                ..adaptive(law)
            })),
        ));
        if matches!(law, LawKind::Thesis | LawKind::CraigHsuSastry) {
            out.push((
                format!("{law:?}, filtered acceleration"),
                ControllerSpec::Adaptive(Box::new(AdaptiveSpec {
                    acceleration: AccelerationChoice::Filtered,
                    ..adaptive(law)
                })),
            ));
        }
    }
    out
}

/// The switching cycle's supervisor (crates/io/scenarios/switching-cycle.toml).
fn supervisor(start: Mode, signal: DetectionSignal, criterion: CriterionKind) -> SupervisorSpec {
    let mut s = SupervisorSpec {
        start,
        model: believed(),
        pd: PdSpec {
            kp: vec![1e5, 1e5, 2e4],
            kv: vec![1000.0, 1000.0, 150.0],
            gravity_compensation: true,
            ..Default::default()
        },
        estimator: estimator(EstimatorKind::Torque),
        adaptive: AdaptiveSpec {
            model: ControllerModelSpec::default(),
            ..adaptive(LawKind::Composite)
        },
        ..Default::default()
    };
    s.detection.signal = signal;
    s.switch_back.criterion = criterion;
    s.switch_back.disturbance_bound = Some(vec![30.0, 20.0, 3.0]);
    s.switch_back.servo_tolerance = 0.15;
    s
}

#[test]
fn every_controller_steps_and_error_paths_allocate_nothing() {
    let plant = plant_model();
    let q0 = q0();
    let mut resets = Vec::new();
    for (name, mut spec) in every_controller() {
        let mut c = build_controller(&plant, &mut spec, &ctx(&q0))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut errors = 0;
        let mut probes = 0;
        let mut torques = Vec::new();
        let steps = closed_loop(c.as_mut(), 3000, 1.5, |c, k, y, r, tau| {
            if k % 250 == 7 {
                errors += wrong_lengths(c, &name, k as f64 * PERIOD, y, r);
                probes += 1;
            }
            torques.extend_from_slice(tau);
        });
        assert_eq!(steps, 0, "{name}: allocations in 3000 steps");
        assert_eq!(errors, 0, "{name}: allocations on the error path");
        assert!(probes > 0);
        // The error path leaves no trace: the same run without it gives the same torques.
        let mut twin = build_controller(&plant, &mut spec.clone(), &ctx(&q0)).unwrap();
        let mut k_tau = 0;
        closed_loop(twin.as_mut(), 3000, 1.5, |_, _, _, _, tau| {
            assert!(
                tau.iter()
                    .zip(&torques[k_tau..k_tau + 3])
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{name}: the run with wrong-length steps differs at entry {k_tau}"
            );
            k_tau += 3;
        });
        // reset() may allocate; the steps after it may not, from the first one.
        let counters = c.counters();
        let ((), n_reset) = counting(|| c.reset());
        resets.push(format!("{name}: {counters:?}, reset {n_reset}"));
        let again = closed_loop(c.as_mut(), 1000, 0.5, |_, _, _, _, _| {});
        assert_eq!(again, 0, "{name}: allocations in steps after reset");
    }
    println!("allocations in reset():\n{}", resets.join("\n"));
}

/// Steps the supervisor of `spec` through the cycle (the grasp at 8 s): zero allocations in
/// its steps and on its error path, in both modes. Returns its switches (to PD, to adaptive)
/// and whether the switch-back criterion was ever evaluated.
fn supervisor_cycle(label: &str, mut spec: SupervisorSpec, steps: usize) -> ((u64, u64), bool) {
    let plant = plant_model();
    let q0 = q0();
    let mut sv =
        build_supervisor(&plant, &mut spec, &ctx(&q0)).unwrap_or_else(|e| panic!("{label}: {e}"));
    let mut errors = 0;
    let mut probed = [false; 2];
    let mut evaluated = false;
    let mut view = Vec::new();
    let counted = closed_loop(&mut sv, steps, 8.0, |c, k, y, r, _| {
        if k % 499 == 3 {
            errors += wrong_lengths(c, label, k as f64 * PERIOD, y, r);
            if view.is_empty() {
                view = vec![0.0; c.view_columns().len()];
            }
            c.view(&mut view);
            probed[view[0] as usize] = true;
        }
        if k % 10 == 0 {
            if view.is_empty() {
                view = vec![0.0; c.view_columns().len()];
            }
            c.view(&mut view);
            // Column 5: the switch-back criterion's last value (NaN until evaluated).
            evaluated |= !view[5].is_nan();
        }
    });
    assert_eq!(
        counted, 0,
        "{label}: allocations in {steps} supervisor steps"
    );
    assert_eq!(errors, 0, "{label}: allocations on the error path");
    let sw = sv.switches();
    // Both modes were probed when the supervisor was in both.
    let (in_pd, in_adaptive) = (
        spec.start == Mode::Pd || sw.0 > 0,
        spec.start == Mode::Adaptive || sw.1 > 0,
    );
    assert!(
        probed[0] || !in_pd,
        "{label}: error path not probed in PD mode"
    );
    assert!(
        probed[1] || !in_adaptive,
        "{label}: error path not probed in adaptive mode"
    );
    let counters = sv.counters();
    let ((), n_reset) = counting(|| sv.reset());
    println!(
        "{label}: switches {sw:?}, criterion evaluated {evaluated}, {counters:?}, reset allocated {n_reset}"
    );
    let again = closed_loop(&mut sv, 500, 0.25, |_, _, _, _, _| {});
    assert_eq!(again, 0, "{label}: allocations in steps after reset");
    (sw, evaluated)
}

/// The supervisor starting in each mode, with each detection signal and each switch-back
/// criterion; the defaults' full cycle (PD -> adaptive -> PD -> adaptive) is required, so
/// that the counted steps include both switches, the blends and the identification phase.
#[test]
fn supervisor_steps_allocate_nothing_in_every_mode_signal_and_criterion() {
    let mut to_pd = 0;
    let mut to_adaptive = 0;
    for start in [Mode::Pd, Mode::Adaptive] {
        for signal in [
            DetectionSignal::Tracking,
            DetectionSignal::Residual,
            DetectionSignal::NormalizedResidual,
            DetectionSignal::ReferenceResidual,
        ] {
            for criterion in [
                CriterionKind::UltimateBound,
                CriterionKind::Thesis,
                CriterionKind::None,
            ] {
                let label = format!("supervisor {start:?} {signal:?} {criterion:?}");
                let (sw, evaluated) =
                    supervisor_cycle(&label, supervisor(start, signal, criterion), 13_000);
                to_pd += sw.0;
                to_adaptive += sw.1;
                if criterion != CriterionKind::None && (start == Mode::Pd || sw.0 > 0) {
                    assert!(evaluated, "{label}: the criterion was never evaluated");
                }
                // The whole cycle: into adaptive mode, back to PD at the grasp, adaptive again.
                let into_adaptive = if start == Mode::Pd { 2 } else { 1 };
                assert!(
                    sw.0 >= 1 && sw.1 >= into_adaptive,
                    "{label}: no full cycle, switches {sw:?}"
                );
            }
        }
    }
    assert!(to_pd > 0 && to_adaptive > 0);
}

/// The supervisor holding each adaptive law (and the energy estimator, the hand-back of the
/// adaptive estimate, no pause, no blend, no identification phase).
#[test]
fn supervisor_steps_allocate_nothing_with_every_law_and_option() {
    let base = || {
        supervisor(
            Mode::Pd,
            DetectionSignal::ReferenceResidual,
            CriterionKind::UltimateBound,
        )
    };
    let mut cases: Vec<(String, SupervisorSpec)> = Vec::new();
    for law in [
        LawKind::Thesis,
        LawKind::CraigHsuSastry,
        LawKind::SlotineLi,
        LawKind::Composite,
    ] {
        let mut s = base();
        s.adaptive.law = law;
        cases.push((format!("supervisor with {law:?}"), s.clone()));
        if matches!(law, LawKind::Thesis | LawKind::CraigHsuSastry) {
            s.adaptive.acceleration = AccelerationChoice::Filtered;
            cases.push((format!("supervisor with {law:?}, filtered acceleration"), s));
        }
    }
    let mut s = base();
    s.estimator.kind = EstimatorKind::Energy;
    cases.push(("supervisor with the energy estimator".into(), s));
    let mut s = base();
    s.hand_back = HandBack::Adaptive;
    s.pause_estimator = false;
    s.blend = 0.0;
    s.identification.duration = 0.0;
    cases.push((
        "supervisor: hand back adaptive, no pause, no blend, no identification".into(),
        s,
    ));
    // The payload's mass bounded below the grasp's 25 kg: the bounds act after it.
    let mut s = base();
    s.estimator.friction = FrictionChoice::ViscousCoulomb;
    let below_grasp = vec![BoundSpec {
        param: "link3.m".into(),
        lower: 9.0,
        upper: 16.0,
    }];
    s.estimator.bounds = below_grasp.clone();
    s.adaptive.bounds = below_grasp;
    s.adaptive.bounds_mode = BoundsMode::Reset;
    cases.push(("supervisor: viscous+coulomb, bounds that act".into(), s));
    // The payload as the estimate: the consistency projection at the hand-over, the point
    // mass's derived inertia in the torque rows and the composite law.
    for e in ["payload", "payload-point-mass"] {
        let mut s = base();
        s.estimator.estimate = sacm_core::config::EstimateSpec::Named(e.into());
        cases.push((format!("supervisor estimating the {e}"), s));
    }
    for (label, spec) in cases {
        let (sw, _) = supervisor_cycle(&label, spec, 13_000);
        assert!(sw.0 >= 1 && sw.1 >= 1, "{label}: switches {sw:?}");
    }
}

/// Every estimator kind and option, updated directly on the closed loop's data; `restart`
/// and `set_estimate` (the supervisor's hand-overs, inside its step) allocate nothing either.
#[test]
fn estimator_updates_allocate_nothing() {
    let own = arm_with(&payload(10.0, 0.25));
    let mut specs: Vec<(String, EstimatorSpec)> = Vec::new();
    for kind in [EstimatorKind::Torque, EstimatorKind::Energy] {
        for friction in [
            FrictionChoice::None,
            FrictionChoice::Viscous,
            FrictionChoice::Coulomb,
            FrictionChoice::ViscousCoulomb,
        ] {
            for forgetting in [
                ForgettingKind::BoundedGain,
                ForgettingKind::Exponential,
                ForgettingKind::None,
            ] {
                let s = EstimatorSpec {
                    friction,
                    forgetting,
                    ..estimator(kind)
                };
                specs.push((format!("{kind:?} {friction:?} {forgetting:?}"), s));
            }
        }
        for mode in [BoundsMode::Project, BoundsMode::Reset] {
            let s = EstimatorSpec {
                bounds_mode: mode,
                bounds: tight_mass_bound(),
                ..estimator(kind)
            };
            specs.push((format!("{kind:?} bounds {mode:?}"), s));
        }
        let s = EstimatorSpec {
            estimate: sacm_core::config::EstimateSpec::Named("all".into()),
            ..estimator(kind)
        };
        specs.push((format!("{kind:?} all bodies"), s));
    }
    for e in ["payload", "payload-point-mass"] {
        let s = EstimatorSpec {
            estimate: sacm_core::config::EstimateSpec::Named(e.into()),
            ..estimator(EstimatorKind::Torque)
        };
        specs.push((format!("Torque estimating the {e}"), s));
    }
    let s = EstimatorSpec {
        discretisation: EnergyDiscretisation::Thesis,
        friction: FrictionChoice::ViscousCoulomb,
        ..estimator(EstimatorKind::Energy)
    };
    specs.push(("Energy thesis discretisation".into(), s));
    let mut ests: Vec<(String, Box<dyn Estimator>)> = specs
        .into_iter()
        .map(|(name, mut s)| {
            let e = build_estimator(&mut s, &own, PERIOD, "controller.estimator")
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, e)
        })
        .collect();
    let mut counted = vec![0; ests.len()];
    let mut pd = build_controller(
        &plant_model(),
        &mut ControllerSpec::Pd(PdControllerSpec {
            kp: vec![1e5, 1e5, 2e4],
            kv: vec![1000.0, 1000.0, 150.0],
            gravity_compensation: true,
            model: believed(),
            ..Default::default()
        }),
        &ctx(&q0()),
    )
    .unwrap();
    let mut resets = Vec::new();
    let mut acted = 0;
    closed_loop(pd.as_mut(), 4000, 1.5, |_, k, y, _, _| {
        let Some(applied) = y.tau else { return };
        for (i, (name, e)) in ests.iter_mut().enumerate() {
            let (res, n) = counting(|| {
                let res = e.update(y, applied);
                let looks = (
                    e.estimate()[0],
                    e.gain_norm(),
                    e.gain()[(0, 0)],
                    e.forgetting_rate(),
                    e.prediction_error(),
                    e.prediction_error_rows().len(),
                    e.rows().map(|(w, yv)| w[(0, 0)] + yv[0]),
                    e.bound_actions(),
                );
                std::hint::black_box(looks);
                res
            });
            res.unwrap_or_else(|err| panic!("{name}: {err}"));
            counted[i] += n;
            if k == 2500 {
                // A hand-over and a new identification, as the supervisor does them.
                let ((), n) = counting(|| {
                    let mut theta = [0.0; 64];
                    let p = e.estimate().len();
                    theta[..p].copy_from_slice(e.estimate());
                    theta[0] += 1.0;
                    e.set_estimate(&theta[..p]);
                    e.restart();
                });
                counted[i] += n;
            }
            if k == 3999 {
                acted += e.bound_actions();
                let ((), n) = counting(|| e.reset());
                resets.push(format!("{name}: reset {n}"));
            }
        }
    });
    for ((name, _), n) in ests.iter().zip(&counted) {
        assert_eq!(
            *n, 0,
            "{name}: allocations in updates, restart or set_estimate"
        );
    }
    assert!(acted > 0, "the bounds never acted");
    println!("allocations in Estimator::reset():\n{}", resets.join("\n"));
}

/// Every trajectory kind, evaluated over many periods (and past its end), and a Cartesian
/// target out of reach (an error path).
#[test]
fn trajectory_evaluations_allocate_nothing() {
    let geo = ThesisGeometry::new(1.0, 0.6);
    let circle = CartesianShape::Circle {
        center: Vector3::new(0.8, 0.3, 0.4),
        radius: 0.2,
        u: Vector3::x(),
        v: Vector3::z(),
        omega: 1.5,
        phase: 0.3,
    };
    let line = CartesianShape::Line {
        p0: Vector3::new(0.8, 0.3, 0.4),
        p1: Vector3::new(0.9, -0.2, 0.6),
        t0: 0.5,
        t1: 2.5,
    };
    let mut trajectories: Vec<(&str, Box<dyn Trajectory>)> = vec![
        ("harmonic", Box::new(harmonic())),
        (
            "harmonic, 6 joints",
            Box::new(
                Harmonic::new(
                    vec![0.1; 6],
                    vec![0.2; 6],
                    vec![0.3; 6],
                    0.7,
                    vec![[2.0, 1.0]; 6],
                )
                .unwrap(),
            ),
        ),
        (
            "set point",
            Box::new(SetPoint {
                q: vec![0.1, 0.2, 0.3],
            }),
        ),
        (
            "quintic",
            Box::new(Quintic::new(vec![0.0; 3], vec![0.5, -0.3, 0.2], 0.5, 2.5).unwrap()),
        ),
        (
            "cartesian circle",
            Box::new(CartesianPath::new(geo, circle, [0.0, 0.4, -0.9], 5.0, 1e-2).unwrap()),
        ),
        (
            "cartesian line",
            Box::new(CartesianPath::new(geo, line, [0.0, 0.4, -0.9], 5.0, 1e-2).unwrap()),
        ),
    ];
    for (name, tr) in trajectories.iter_mut() {
        let n = tr.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (res, counted) = counting(|| {
            for k in 0..5000 {
                tr.eval(k as f64 * PERIOD, &mut q, &mut qd, &mut qdd)?;
            }
            Ok::<_, sacm_core::sim::trajectory::TrajectoryError>(())
        });
        res.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(counted, 0, "{name}: allocations in 5000 evaluations");
        assert!(q.iter().chain(&qd).chain(&qdd).all(|x| x.is_finite()));
    }
    // A line that leaves the workspace after the checked duration: the evaluation fails
    // (unreachable target) without allocating.
    let away = CartesianShape::Line {
        p0: Vector3::new(0.8, 0.3, 0.4),
        p1: Vector3::new(3.0, 0.3, 0.4),
        t0: 0.0,
        t1: 10.0,
    };
    let mut tr = CartesianPath::new(geo, away, [0.0, 0.4, -0.9], 0.5, 1e-2).unwrap();
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (res, counted) = counting(|| tr.eval(10.0, &mut q, &mut qd, &mut qdd));
    assert!(
        matches!(
            res,
            Err(sacm_core::sim::trajectory::TrajectoryError::Ik {
                source: sacm_core::dynamics::thesis_kinematics::IkError::Unreachable { .. },
                ..
            })
        ),
        "{res:?}"
    );
    assert_eq!(
        counted, 0,
        "allocations on the unreachable-target error path"
    );
}

/// The positive-definiteness guard of the computed-torque laws acting inside a step (a
/// handed-over estimate whose `H_hat` is indefinite, as in embedding.rs): the step allocates
/// nothing; the event is formatted when polled.
#[test]
fn the_guard_acting_inside_a_step_allocates_nothing() {
    use sacm_core::config::build_adaptive_law;
    let model = builtin("puma560").unwrap();
    let q0 = [0.0, 0.8, -1.2, 0.0, 0.6, 0.0];
    for law in [LawKind::Thesis, LawKind::CraigHsuSastry] {
        // The last body: an estimate the handing-over does not project (a payload estimate
        // would start physically consistent).
        let mut spec = AdaptiveSpec {
            law,
            lambda: vec![20.0; 6],
            gamma: GainSpec::Scalar(0.1),
            estimate: sacm_core::config::EstimateSpec::Named("last-body".into()),
            ..Default::default()
        };
        let mut c = build_adaptive_law(&model, &mut spec, &ctx(&q0), "controller").unwrap();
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
        c.step(0.0, &y, &r, &mut tau).unwrap();
        let bad = vec![-10.0; c.theta().len()];
        for k in 1..4 {
            c.restart_from(&bad);
            let (res, n) = counting(|| c.step(k as f64 * PERIOD, &y, &r, &mut tau));
            res.unwrap();
            assert_eq!(n, 0, "{law:?}: allocations in a step where the guard acts");
        }
        assert_eq!(c.counters().guard_actions, 3, "{law:?}");
        assert!(tau.iter().all(|x| x.is_finite()));
        let ev = c.poll_event().expect("the first guard action is reported");
        assert_eq!(ev.kind, "guard");
        assert!(ev.detail.contains("not positive definite"), "{}", ev.detail);
        assert!(c.poll_event().is_none(), "{law:?}: reported once");
        // A reset forgets an unpolled report.
        c.restart_from(&bad);
        c.reset();
        c.restart_from(&bad);
        c.step(0.0, &y, &r, &mut tau).unwrap();
        c.reset();
        assert!(c.poll_event().is_none(), "{law:?}: reset keeps a report");
    }
}

/// `acceleration = measured` given a measurement without accelerations: an error that names
/// the missing slice, without allocating (as a wrong length).
#[test]
fn a_missing_measured_acceleration_is_an_error_without_allocation() {
    let plant = plant_model();
    let q0 = q0();
    let mut specs: Vec<(String, ControllerSpec)> = Vec::new();
    for law in [LawKind::Thesis, LawKind::CraigHsuSastry] {
        specs.push((
            format!("{law:?}"),
            ControllerSpec::Adaptive(Box::new(adaptive(law))),
        ));
        let mut sv = supervisor(
            Mode::Adaptive,
            DetectionSignal::ReferenceResidual,
            CriterionKind::UltimateBound,
        );
        sv.adaptive.law = law;
        specs.push((
            format!("supervisor with {law:?}"),
            ControllerSpec::Supervisor(Box::new(sv)),
        ));
    }
    let z = [0.0; 3];
    for (name, mut spec) in specs {
        let mut c = build_controller(&plant, &mut spec, &ctx(&q0)).unwrap();
        let y = Measurement {
            q: &q0,
            qd: &z,
            qdd: None,
            tau: None,
        };
        let r = Reference {
            q: &q0,
            qd: &z,
            qdd: &z,
        };
        let mut tau = [0.0; 3];
        let (res, n) = counting(|| c.step(0.0, &y, &r, &mut tau));
        match res {
            Err(ControlError::Length {
                what,
                len: 0,
                expected: 3,
            }) if what.starts_with("measurement.qdd") => {}
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(
            n, 0,
            "{name}: allocations on the missing-acceleration error path"
        );
    }
}

// Error paths outside what the controllers' steps reach through `check_step`.

/// An estimator updated directly with a wrong slice length (after a good sample, so that
/// the bad one forms an equation and reads `tau`): an error, without allocating.
#[test]
fn estimator_update_with_a_wrong_length_is_an_error_without_allocation() {
    let own = arm_with(&payload(10.0, 0.25));
    let (good, short) = ([0.1; 3], [0.1; 2]);
    let mut failures = Vec::new();
    for kind in [EstimatorKind::Torque, EstimatorKind::Energy] {
        for (what, q, qd, tau) in [
            ("q", &short[..], &good[..], &good[..]),
            ("qd", &good[..], &short[..], &good[..]),
            ("tau", &good[..], &good[..], &short[..]),
        ] {
            let mut e = build_estimator(&mut estimator(kind), &own, PERIOD, "estimator").unwrap();
            let ok = Measurement {
                q: &good,
                qd: &good,
                qdd: None,
                tau: None,
            };
            e.update(&ok, &good).unwrap();
            let y = Measurement {
                q,
                qd,
                qdd: None,
                tau: None,
            };
            let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                counting(|| e.update(&y, tau).is_err())
            }));
            match res {
                Ok((true, 0)) => {}
                Ok((true, n)) => failures.push(format!("{kind:?} {what}: error, {n} allocations")),
                Ok((false, _)) => failures.push(format!("{kind:?} {what}: accepted")),
                Err(_) => failures.push(format!("{kind:?} {what}: panicked")),
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The computed-torque laws' error when `H_hat` is not positive definite at their first
/// step (the guard has no valid model to keep): no allocation.
#[test]
fn an_indefinite_first_model_is_an_error_without_allocation() {
    use sacm_core::control::*;
    use sacm_core::estimation::*;
    let model = builtin("puma560").unwrap();
    let par =
        Parameterization::new(&model, &Unknowns::AllBodies, FrictionColumns::default()).unwrap();
    let p = par.count();
    let mut c = AdaptiveComputedTorque::new(
        AdaptiveConfig {
            lambda: vec![20.0; 6],
            signal: AdaptationSignal::CraigHsuSastry { psi: vec![5.0; 6] },
            gamma: vec![0.1; p],
            acceleration: AccelerationSource::Measured,
            period: PERIOD,
            adapt_every: 1,
            bounds: Bounds::unbounded(p),
        },
        par,
        model,
    )
    .unwrap();
    // The hand-over also makes the estimate the last valid one.
    c.set_estimate(&vec![-10.0; p]);
    let (q, z) = ([0.0, 0.8, -1.2, 0.0, 0.6, 0.0], [0.0; 6]);
    let y = Measurement {
        q: &q,
        qd: &z,
        qdd: Some(&z),
        tau: None,
    };
    let r = Reference {
        q: &q,
        qd: &z,
        qdd: &z,
    };
    let mut tau = [0.0; 6];
    let (res, n) = counting(|| c.step(0.0, &y, &r, &mut tau).is_err());
    assert!(res, "an indefinite first H_hat was accepted");
    assert_eq!(n, 0, "allocations on the error path");
}

/// A Cartesian target on joint 1's axis (a singular pose): the evaluation fails without
/// allocating.
#[test]
fn a_singular_cartesian_target_is_an_error_without_allocation() {
    let geo = ThesisGeometry::new(1.0, 0.6);
    let onto_axis = CartesianShape::Line {
        p0: Vector3::new(0.8, 0.3, 0.4),
        p1: Vector3::new(0.0, 0.0, 1.2),
        t0: 0.0,
        t1: 10.0,
    };
    let mut tr = CartesianPath::new(geo, onto_axis, [0.0, 0.4, -0.9], 0.5, 1e-2).unwrap();
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (res, n) = counting(|| tr.eval(10.0, &mut q, &mut qd, &mut qdd).is_err());
    assert!(res, "a target on joint 1's axis was accepted");
    assert_eq!(n, 0, "allocations on the singular-target error path");
}

/// Issue "Faults and hostile input": the measurement guard's hold, safe mode (the model's
/// prediction, the damping, the scale to the limits), exit and rejoin inside `step` allocate
/// nothing (their events are formatted when polled, outside the step).
#[test]
fn the_measurement_guard_hold_safe_mode_and_rejoin_allocate_nothing() {
    let plant = builtin("puma560").unwrap();
    let q0 = [0.0, 0.8, -1.2, 0.0, 0.6, 0.0];
    let mut spec = sacm_core::config::ControllerSpec::default();
    let mut c = build_controller(&plant, &mut spec, &ctx(&q0)).unwrap();
    let z = [0.0; 6];
    let nan = [f64::NAN; 6];
    let r = Reference {
        q: &q0,
        qd: &z,
        qdd: &z,
    };
    let mut tau = [0.0; 6];
    let mut total = 0;
    for k in 0..400 {
        // Valid, then 100 NaN samples (hold, then the safe mode), then valid again (the
        // exit after the window, the rejoin).
        let q: &[f64] = if (100..200).contains(&k) { &nan } else { &q0 };
        let y = Measurement {
            q,
            qd: &z,
            qdd: Some(&z),
            tau: None,
        };
        let (res, n) = counting(|| c.step(k as f64 * PERIOD, &y, &r, &mut tau));
        res.unwrap();
        assert!(tau.iter().all(|x| x.is_finite()), "step {k}: {tau:?}");
        if k > 0 {
            total += n;
        }
    }
    assert_eq!(total, 0, "allocations in the guard's steps");
    let mut kinds = Vec::new();
    while let Some(e) = c.poll_event() {
        kinds.push(e.kind);
    }
    assert_eq!(
        kinds,
        ["sensor-invalid", "safe-mode", "safe-mode", "sensor-valid"]
    );
}
