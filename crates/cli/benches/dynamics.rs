//! Criterion benches of the dynamics core on the Panda (9 dof) and UR5 URDFs, with the
//! `dynibo` crate on the same files and the same states as a peer in the same run.
//! Each iteration evaluates a batch of 64 random states; criterion reports time per batch and
//! (through `Throughput::Elements`) per call.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::DMatrix;
use sacm_core::dynamics::base_parameters::random_states;
use sacm_core::dynamics::*;

const BATCH: usize = 64;

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

struct Case {
    name: &'static str,
    path: String,
}

/// Removes `<mimic .../>` elements.
fn strip_mimic(urdf: &str) -> String {
    let mut out = String::with_capacity(urdf.len());
    let mut rest = urdf;
    while let Some(a) = rest.find("<mimic") {
        out.push_str(&rest[..a]);
        let b = rest[a..].find("/>").expect("self-closing <mimic/>") + a + 2;
        rest = &rest[b..];
    }
    out.push_str(rest);
    out
}

fn bench_model(c: &mut Criterion, case: &Case) {
    let mut model = sacm_io::load_model(&case.path, &[]).expect("model loads");
    // dynibo's gravity is fixed at standard gravity; use the same for the cross-check.
    model
        .set_gravity(nalgebra::Vector3::new(0.0, 0.0, -9.80665))
        .unwrap();
    let n = model.dof();
    let states = random_states(&model, BATCH, 7);
    let mut ws = Workspace::new(&model);
    let taus: Vec<Vec<f64>> = states
        .iter()
        .map(|(q, qd, qdd)| {
            let mut t = vec![0.0; n];
            rnea(&model, &mut ws.rnea, q, qd, qdd, &mut t).unwrap();
            t
        })
        .collect();

    // The peer, on the same URDF; states permuted into its joint order by name. dynibo
    // rejects <mimic> tags, which sacm (like Pinocchio) reads as independent joints anyway:
    // give it a copy without them, so both solve the same problem.
    let peer_path = std::env::temp_dir().join(format!("sacm-bench-{}.urdf", case.name));
    std::fs::write(
        &peer_path,
        strip_mimic(&std::fs::read_to_string(&case.path).unwrap()),
    )
    .unwrap();
    let mut peer = dynibo::Robot::from_urdf(&peer_path).expect("dynibo loads the URDF");
    assert_eq!(peer.joint_count(), n, "{}: dof differ", case.name);
    let perm: Vec<usize> = (0..n)
        .map(|i| model.joint_index(peer.joint_name(i).unwrap()).unwrap())
        .collect();
    let to_peer = |x: &[f64]| perm.iter().map(|&k| x[k]).collect::<Vec<f64>>();
    let pstates: Vec<_> = states
        .iter()
        .map(|(q, qd, qdd)| (to_peer(q), to_peer(qd), to_peer(qdd)))
        .collect();
    let ptaus: Vec<_> = taus.iter().map(|t| to_peer(t)).collect();
    // Cross-check before timing: both compute the same torques.
    let mut pt = vec![0.0; n];
    peer.inverse_dynamics(&pstates[0].0, &pstates[0].1, &pstates[0].2, &[], &mut pt)
        .unwrap();
    for (i, &k) in perm.iter().enumerate() {
        assert!(
            (pt[i] - taus[0][k]).abs() < 1e-8 * (1.0 + taus[0][k].abs()),
            "{}: dynibo disagrees on joint {i}: {pt:?} vs {:?} perm {perm:?}",
            case.name,
            taus[0]
        );
    }

    let mut g = c.benchmark_group(case.name);
    g.throughput(Throughput::Elements(BATCH as u64));
    let mut tau = vec![0.0; n];
    g.bench_function("sacm/rnea", |b| {
        b.iter(|| {
            for (q, qd, qdd) in &states {
                rnea(&model, &mut ws.rnea, q, qd, qdd, &mut tau).unwrap();
                black_box(&tau);
            }
        })
    });
    g.bench_function("dynibo/rnea", |b| {
        b.iter(|| {
            for (q, qd, qdd) in &pstates {
                peer.inverse_dynamics(q, qd, qdd, &[], &mut tau).unwrap();
                black_box(&tau);
            }
        })
    });
    let mut m = DMatrix::zeros(n, n);
    g.bench_function("sacm/crba", |b| {
        b.iter(|| {
            for (q, _, _) in &states {
                crba(&model, &mut ws.crba, q, &mut m).unwrap();
                black_box(&m);
            }
        })
    });
    let mut pm = vec![0.0; n * n];
    g.bench_function("dynibo/crba", |b| {
        b.iter(|| {
            for (q, _, _) in &pstates {
                peer.mass_matrix(q, &mut pm).unwrap();
                black_box(&pm);
            }
        })
    });
    let mut qdd_out = vec![0.0; n];
    g.bench_function("sacm/aba", |b| {
        b.iter(|| {
            for ((q, qd, _), t) in states.iter().zip(&taus) {
                aba(&model, &mut ws.aba, q, qd, t, &mut qdd_out).unwrap();
                black_box(&qdd_out);
            }
        })
    });
    // The generic recursions, when the model's structure has generated kernels (the UR5).
    if model.generated_kernel().is_some() {
        let mut generic = model.clone();
        generic.set_generated_kernels(false);
        g.bench_function("sacm-generic/rnea", |b| {
            b.iter(|| {
                for (q, qd, qdd) in &states {
                    rnea(&generic, &mut ws.rnea, q, qd, qdd, &mut tau).unwrap();
                    black_box(&tau);
                }
            })
        });
        g.bench_function("sacm-generic/aba", |b| {
            b.iter(|| {
                for ((q, qd, _), t) in states.iter().zip(&taus) {
                    aba(&generic, &mut ws.aba, q, qd, t, &mut qdd_out).unwrap();
                    black_box(&qdd_out);
                }
            })
        });
    }
    g.bench_function("dynibo/aba", |b| {
        b.iter(|| {
            for ((q, qd, _), t) in pstates.iter().zip(&ptaus) {
                peer.forward_dynamics(q, qd, t, &[], &mut qdd_out).unwrap();
                black_box(&qdd_out);
            }
        })
    });
    let mut y = DMatrix::zeros(n, 10 * n);
    g.bench_function("sacm/regressor", |b| {
        b.iter(|| {
            for (q, qd, qdd) in &states {
                joint_torque_regressor(&model, &mut ws.regressor, q, qd, qdd, &mut y).unwrap();
                black_box(&y);
            }
        })
    });
    g.bench_function("sacm/fk", |b| {
        b.iter(|| {
            for (q, _, _) in &states {
                forward_kinematics(&model, &mut ws.kinematics, q).unwrap();
                black_box(&ws.kinematics.o);
            }
        })
    });
    let mut frames = vec![dynibo::Frame::identity(); peer.link_count()];
    g.bench_function("dynibo/fk", |b| {
        b.iter(|| {
            for (q, _, _) in &pstates {
                peer.forward_kinematics_all(q, &mut frames).unwrap();
                black_box(&frames);
            }
        })
    });
    let tip = model.tip_frame();
    let mut jac = DMatrix::zeros(6, n);
    g.bench_function("sacm/jacobian", |b| {
        b.iter(|| {
            for (q, _, _) in &states {
                forward_kinematics(&model, &mut ws.kinematics, q).unwrap();
                frame_jacobian(&model, &ws.kinematics, tip, &mut jac).unwrap();
                black_box(&jac);
            }
        })
    });
    let tip_link = peer
        .link_id(&model.frames()[tip].name)
        .expect("tip link known to dynibo");
    let mut pj = vec![0.0; 6 * n];
    g.bench_function("dynibo/jacobian", |b| {
        b.iter(|| {
            for (q, _, _) in &pstates {
                peer.jacobian(q, tip_link, &mut pj).unwrap();
                black_box(&pj);
            }
        })
    });
    g.finish();
}

/// `sacm_core::sin_cos::sin_cos` (one angle, and two to four at once by `sin_cos_n`) against
/// the C library's, on the same 64 joint angles.
fn bench_sin_cos(c: &mut Criterion) {
    let xs: Vec<f64> = (0..BATCH)
        .map(|k| -3.0 + 6.0 * k as f64 / BATCH as f64)
        .collect();
    let mut g = c.benchmark_group("sin_cos");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("sacm", |b| {
        b.iter(|| {
            for &x in &xs {
                black_box(sacm_core::sin_cos::sin_cos(black_box(x)));
            }
        })
    });
    g.bench_function("sacm-x2", |b| {
        b.iter(|| {
            for x in xs.chunks_exact(2) {
                black_box(sacm_core::sin_cos::sin_cos_n(black_box([x[0], x[1]])));
            }
        })
    });
    g.bench_function("sacm-x3", |b| {
        b.iter(|| {
            for x in xs.chunks_exact(3) {
                black_box(sacm_core::sin_cos::sin_cos_n(black_box([x[0], x[1], x[2]])));
            }
        })
    });
    g.bench_function("sacm-x4", |b| {
        b.iter(|| {
            for x in xs.chunks_exact(4) {
                black_box(sacm_core::sin_cos::sin_cos_n(black_box([
                    x[0], x[1], x[2], x[3],
                ])));
            }
        })
    });
    g.bench_function("libm", |b| {
        b.iter(|| {
            for &x in &xs {
                black_box(black_box(x).sin_cos());
            }
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_sin_cos(c);
    for case in [
        Case {
            name: "panda",
            path: repo("models/urdf/panda/panda.urdf"),
        },
        Case {
            name: "ur5",
            path: repo("models/urdf/ur5/ur5.urdf"),
        },
    ] {
        bench_model(c, &case);
    }
}

criterion_group! {
    name = dynamics;
    config = Criterion::default().without_plots().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(dynamics);
