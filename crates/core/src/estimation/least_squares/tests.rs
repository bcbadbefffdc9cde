//! The recursion against the batch solution, and bounded-gain forgetting without excitation.

use super::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Without forgetting, the recursion equals the batch least-squares solution with the
/// prior `(theta0, Gamma0^-1)`.
#[test]
fn recursion_equals_batch_solution() {
    let (p, m, samples, h) = (4, 2, 30, 0.01);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let cfg = LsGainConfig {
        initial: 10.0,
        forgetting: Forgetting::None,
    };
    let mut ls = LeastSquares::new(cfg, p, m).unwrap();
    let mut theta = vec![0.0; p];
    let mut normal = DMatrix::identity(p, p) / 10.0;
    let mut rhs = nalgebra::DVector::zeros(p);
    for _ in 0..samples {
        let w = DMatrix::from_fn(m, p, |_, _| rng.random_range(-1.0..1.0));
        let y: Vec<f64> = (0..m).map(|_| rng.random_range(-1.0..1.0)).collect();
        assert!(ls.update(&w, &y, h, &mut theta));
        normal += h * w.transpose() * &w;
        rhs += h * w.transpose() * nalgebra::DVector::from_row_slice(&y);
    }
    let want = normal.clone().cholesky().unwrap().solve(&rhs);
    let gamma_want = normal.try_inverse().unwrap();
    for i in 0..p {
        assert!(
            (theta[i] - want[i]).abs() < 1e-10,
            "{} vs {}",
            theta[i],
            want[i]
        );
        for j in 0..p {
            assert!((ls.gamma()[(i, j)] - gamma_want[(i, j)]).abs() < 1e-10);
        }
    }
}

/// Bounded-gain forgetting with no excitation: the gain grows to the bound and stays.
#[test]
fn bounded_gain_does_not_wind_up() {
    let p = 3;
    let cfg = LsGainConfig {
        initial: 0.1,
        forgetting: Forgetting::BoundedGain {
            rate: 50.0,
            max_norm: 10.0,
        },
    };
    let mut ls = LeastSquares::new(cfg, p, 1).unwrap();
    ls.check_period(0.001).unwrap();
    let w = DMatrix::zeros(1, p);
    let mut theta = vec![1.0; p];
    let mut peak: f64 = 0.0;
    for _ in 0..200_000 {
        ls.update(&w, &[0.0], 0.001, &mut theta);
        peak = peak.max(ls.norm());
    }
    assert!(peak <= 10.0, "peak {peak}");
    assert!(ls.norm() > 9.9, "grew to {}", ls.norm());
}
