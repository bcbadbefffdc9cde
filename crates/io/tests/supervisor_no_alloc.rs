//! Issue 5: a supervisor step allocates nothing, in either mode and across a switch
//! (events are recorded without allocating and formatted when polled, outside the step).

use std::alloc::{GlobalAlloc, Layout, System};

use sacm_core::control::{Measurement, Reference};
use sacm_io::resolve::resolve;
use sacm_io::scenario::load_scenario;

struct Counting;
thread_local! {
    static MINE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}
fn allocs() -> usize {
    MINE.with(|c| c.get())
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

#[test]
fn supervisor_steps_do_not_allocate_in_either_mode_or_at_a_switch() {
    for start in ["pd", "adaptive"] {
        let s = load_scenario(
            "switching-cycle",
            &[format!("controller.start=\"{start}\"")],
        )
        .unwrap();
        let mut r = resolve(&s).unwrap();
        let c = &mut r.simulation.controller;
        let n = 3;
        let (mut q, mut qd, qdd) = (vec![0.0; n], vec![0.0; n], vec![0.1; n]);
        let (mut rq, mut rqd, rqdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut tau = vec![0.0; n];
        let mut applied = vec![0.0; n];
        let mut events = 0;
        let mut counted = 0;
        for k in 0..6000 {
            let t = k as f64 * 1e-3;
            for i in 0..n {
                rq[i] = [0.0, 0.4, -0.9][i] + 0.2 * (0.9 * t + i as f64).sin();
                rqd[i] = 0.18 * (0.9 * t + i as f64).cos();
                // A small tracking error, and a large one from t = 4.5 s (a "change").
                let err = if t > 4.5 { 0.05 } else { 1e-4 };
                q[i] = rq[i] - err * (3.0 * t).sin();
                qd[i] = rqd[i] - err * 3.0 * (3.0 * t).cos();
            }
            let y = Measurement {
                q: &q,
                qd: &qd,
                qdd: Some(&qdd),
                tau: if k > 0 { Some(&applied) } else { None },
            };
            let rf = Reference {
                q: &rq,
                qd: &rqd,
                qdd: &rqdd,
            };
            let before = allocs();
            c.step(t, &y, &rf, &mut tau).unwrap();
            counted += allocs() - before;
            applied.copy_from_slice(&tau);
            while c.poll_event().is_some() {
                events += 1;
            }
        }
        assert_eq!(counted, 0, "start {start}: allocations in supervisor steps");
        println!("start {start}: {events} events, 0 allocations in 6000 steps");
    }
}
