//! Criterion bench of one control step of each adaptive law and one update of each estimator
//! (the cases of `sacm bench control`), on the thesis arm with its last body estimated and
//! on the 7-dof Panda (fingers locked) with every body estimated. Each iteration steps
//! through 64 random states; the time per step is the reported time / 64.

use criterion::{criterion_group, criterion_main, Criterion};
use sacm_core::control::{Measurement, Reference};
use sacm_core::dynamics::base_parameters::random_states;
use sacm_core::estimation::Unknowns;
use sacm_io::control_bench::cases;

fn bench(c: &mut Criterion) {
    let root = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/urdf/panda/panda.urdf"
    );
    let models = [
        (
            "thesis-arm",
            sacm_io::load_model("thesis-arm", &[]).unwrap(),
            Unknowns::LastBody,
        ),
        (
            "panda-7dof",
            sacm_io::load_model(
                root,
                &[
                    ("panda_finger_joint1".into(), 0.02),
                    ("panda_finger_joint2".into(), 0.02),
                ],
            )
            .unwrap(),
            Unknowns::AllBodies,
        ),
    ];
    let mut g = c.benchmark_group("control step x64");
    for (name, model, unknowns) in &models {
        let n = model.dof();
        let states = random_states(model, 64, 7);
        let (zeros, applied) = (vec![0.0; n], vec![0.0; n]);
        let mut tau = vec![0.0; n];
        for (case_name, mut case) in cases(model, unknowns).unwrap() {
            g.bench_function(format!("{name} {case_name}"), |b| {
                b.iter(|| {
                    for (q, qd, qdd) in &states {
                        let y = Measurement {
                            q,
                            qd,
                            qdd: Some(qdd),
                            tau: Some(&applied),
                        };
                        let r = Reference { q, qd: &zeros, qdd };
                        case.step(&y, &r, &mut tau).unwrap();
                    }
                    std::hint::black_box(&tau);
                })
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = control;
    // No plots: criterion's plot backend needs system fonts, which a fresh machine lacks.
    config = Criterion::default()
        .without_plots()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(control);
