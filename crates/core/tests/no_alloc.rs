//! A counting global allocator proves the hot functions allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::DMatrix;
use sacm_core::dynamics::*;
use sacm_core::model::builtin::builtin;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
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
    let before = ALLOCS.load(Ordering::SeqCst);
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
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations in hot functions");
    // The counter works: an allocation is seen.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCS.load(Ordering::SeqCst) > after);
    drop(v);
}
