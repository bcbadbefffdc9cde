//! A counting global allocator proves that the implicit plant step (through stick and slip)
//! and the open-loop controller's step allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use sacm_core::control::{Controller, Measurement, OpenLoop, OpenLoopConfig, Reference};
use sacm_core::dynamics::rnea::{gravity_torque, RneaWs};
use sacm_core::model::builtin::builtin;
use sacm_core::sim::implicit::ImplicitEuler;

struct Counting;
thread_local! {
    static MINE: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        MINE.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        MINE.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs() -> usize {
    MINE.with(|c| c.get())
}

#[test]
fn the_implicit_step_and_the_open_loop_step_do_not_allocate() {
    // The PUMA 560 has viscous and Coulomb friction on every joint.
    let arm = builtin("puma560").unwrap();
    let n = arm.dof();
    let q0 = [0.0, 0.8, -1.2, 0.0, 0.6, 0.0];
    let mut g = vec![0.0; n];
    gravity_torque(&arm, &mut RneaWs::new(&arm), &q0, &mut g).unwrap();
    // Gravity held plus +-1.5 Fc on every joint, switching every 50 ms: slides and sticks.
    let t: Vec<f64> = (0..40).map(|k| k as f64 * 0.05).collect();
    let tau: Vec<Vec<f64>> = (0..40)
        .map(|k| {
            (0..n)
                .map(|i| {
                    let s = if (k + i) % 3 == 0 {
                        0.0
                    } else if k % 2 == 0 {
                        1.5
                    } else {
                        -1.5
                    };
                    g[i] + s * arm.joints()[i].friction.coulomb
                })
                .collect()
        })
        .collect();
    let mut ol = OpenLoop::new(&OpenLoopConfig { t, tau }, n, 1e-3).unwrap();
    let mut step = ImplicitEuler::new(&arm);
    let mut x = [0.0; 12];
    x[..6].copy_from_slice(&q0);
    let (zero, mut u) = ([0.0; 6], [0.0; 6]);
    let (mut stuck, mut sliding) = (0usize, 0usize);
    let before = allocs();
    for k in 0..2000 {
        let (q, qd) = x.split_at(6);
        let y = Measurement {
            q,
            qd,
            qdd: None,
            tau: None,
        };
        let r = Reference {
            q,
            qd: &zero,
            qdd: &zero,
        };
        ol.step(k as f64 * 1e-3, &y, &r, &mut u).unwrap();
        step.step(&arm, &u, &mut x, 1e-3).unwrap();
        stuck += x[6..].iter().filter(|v| **v == 0.0).count();
        sliding += x[6..].iter().filter(|v| **v != 0.0).count();
    }
    assert_eq!(allocs() - before, 0, "allocations in 2000 steps");
    // Both regimes were exercised.
    assert!(
        stuck > 1000 && sliding > 1000,
        "stuck {stuck}, sliding {sliding} joint-steps"
    );
}
