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
