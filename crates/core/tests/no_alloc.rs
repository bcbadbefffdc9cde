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
