//! Criterion bench of the whole closed loop: the reference scenario (thesis arm, computed torque,
//! 1 kHz control, RK4 at 1 kHz, every control step recorded). Reported per simulated second;
//! the real-time factor is 1 s divided by the time per iteration.

use criterion::{criterion_group, criterion_main, Criterion};
use sacm_io::resolve::resolve;
use sacm_io::scenario::{load_scenario, SIM_BENCH_SCENARIO};

fn bench(c: &mut Criterion) {
    let mut s = load_scenario(SIM_BENCH_SCENARIO, &[]).unwrap();
    s.duration = 1.0;
    let mut g = c.benchmark_group("sim");
    g.sample_size(20);
    g.bench_function("ct-tracking, 1 simulated second", |b| {
        b.iter_batched(
            || resolve(&s).unwrap().simulation,
            |mut sim| {
                let out = sim.run(&mut |_| {});
                assert!(out.stop.is_horizon());
                out
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group! {
    name = sim;
    // No plots: criterion's plot backend needs system fonts, which a fresh machine lacks.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(sim);
