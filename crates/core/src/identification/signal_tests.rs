use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::TAU;

const FS: f64 = 1000.0;

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

fn filtered(f: &ZeroPhaseLowPass, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    f.apply(x, &mut y).unwrap();
    y
}

#[test]
fn gain_is_one_half_at_cutoff_one_at_dc_and_monotone() {
    for order in [2, 4, 6, 8] {
        for fc in [5.0, 50.0, 200.0, 450.0] {
            let f = ZeroPhaseLowPass::butterworth(order, fc, FS).unwrap();
            let got = (f.order(), f.cutoff_hz(), f.sample_rate_hz());
            assert_eq!(got, (order, fc, FS));
            // Tolerance: rounding a1, a2 (by eps) moves a section's response near its poles by
            // ~eps / (1 + a1 + a2) = eps a0 / (4 K^2) relative; N/2 sections, squared: N eps / K^2
            // (7e-14 at fc = 50 Hz, 7e-12 for N = 8 at fc = 5 Hz), plus 1e-14 for evaluating.
            let k = (PI * fc / FS).tan();
            let tol = 1e-14 + order as f64 * f64::EPSILON / (k * k);
            // One pass has |H(fc)| = 1/sqrt(2); forwards and backwards give |H|^2 = 1/2.
            assert!(
                (f.gain(fc) - 0.5).abs() < tol,
                "N {order} fc {fc}: {}",
                f.gain(fc)
            );
            // b0 = (1 + a1 + a2)/4 makes the DC gain of the rounded coefficients 1.
            assert!((f.gain(0.0) - 1.0).abs() < 1e-15);
            let mut last = 1.0;
            for i in 0..=1000 {
                let fr = 0.5 * FS * i as f64 / 1000.0;
                let g = f.gain(fr);
                assert!(
                    g <= last + tol,
                    "N {order} fc {fc}: not monotone at {fr} Hz"
                );
                last = g;
                // The digital Butterworth's closed form (bilinear with pre-warping).
                let exact = 1.0 / (1.0 + ((PI * fr / FS).tan() / k).powi(2 * order as i32));
                assert!(
                    (g - exact).abs() <= tol * (1.0 + exact),
                    "{fr} Hz: {g} vs {exact}"
                );
            }
            assert!(f.gain(0.5 * FS) < 1e-20, "zeros at Nyquist");
        }
    }
}

#[test]
fn design_matches_scipy_butter() {
    // scipy.signal.butter(N, fc, fs=1000, output="sos") (scipy 1.17.1); scipy puts the gain in
    // the first section, here every section has unit DC gain, so compare the denominators and
    // the product of the b0.
    let cases: [(usize, f64, &[[f64; 2]], f64); 2] = [
        (
            4,
            50.0,
            &[
                [-1.4796742169311934, 0.5558215432824889],
                [-1.7009643319435257, 0.7884997398152979],
            ],
            4.165992044065994e-04,
        ),
        (
            8,
            120.0,
            &[
                [-0.8722883380668814, 0.19660614360378756],
                [-0.9291076526284562, 0.2745509445516173],
                [-1.056235943388, 0.4489456797670903],
                [-1.2861710241112272, 0.7643708874836131],
            ],
            8.218427107298559e-05,
        ),
    ];
    for (order, fc, a, gain) in cases {
        let f = ZeroPhaseLowPass::butterworth(order, fc, FS).unwrap();
        assert_eq!(f.sos().len(), a.len());
        for (s, a) in f.sos().iter().zip(a) {
            // Both are the same closed form evaluated in a different order: a few ulps.
            assert!(
                (s[4] - a[0]).abs() < 1e-14 && (s[5] - a[1]).abs() < 1e-14,
                "{s:?} vs {a:?}"
            );
            assert_eq!((s[1], s[3]), (2.0 * s[0], 1.0));
        }
        let b0: f64 = f.sos().iter().map(|s| s[0]).product();
        assert!((b0 / gain - 1.0).abs() < 1e-13);
    }
}

#[test]
fn filtfilt_matches_scipy_in_the_interior() {
    // scipy.signal.sosfiltfilt(butter(4, 50, fs=1000, output="sos"), x) at k = 300, 500, 700;
    // there scipy's result changes by <= 2.1e-15 when its padding grows from 15 to 600, so its
    // edge transient is gone, and ours (different initial states) too. Rounding: 1e-13.
    let x: Vec<f64> = (0..1000)
        .map(|k| {
            let t = k as f64 / FS;
            (TAU * 7.0 * t).sin()
                + 0.5 * (TAU * 90.0 * t).cos()
                + 0.1 * (TAU * 300.0 * t).sin()
                + 0.2 * t
        })
        .collect();
    let y = filtered(&ZeroPhaseLowPass::butterworth(4, 50.0, FS).unwrap(), &x);
    for (k, v) in [
        (300, 0.6516560053755875),
        (500, 0.10387083437776157),
        (700, -0.44391433662006957),
    ] {
        assert!((y[k] - v).abs() < 1e-13, "y[{k}] = {} vs scipy {v}", y[k]);
    }
}

#[test]
fn passband_sinusoids_pass_and_stopband_is_attenuated_to_gain() {
    let (fc, order, n) = (50.0, 4, 2000);
    let f = ZeroPhaseLowPass::butterworth(order, fc, FS).unwrap();
    let comps = [(5.0, 1.0, 0.0), (12.0, 0.5, 0.3), (200.0, 0.2, 1.1)];
    let wave = |c: &[(f64, f64, f64)], k: usize, g: &dyn Fn(f64) -> f64| {
        let t = k as f64 / FS;
        c.iter()
            .map(|&(fr, a, ph)| g(fr) * a * (TAU * fr * t + ph).sin())
            .sum::<f64>()
    };
    // Away from the first and last 10% (200 samples): the slowest pole has radius
    // sqrt(0.7885) = 0.888, so edge transients (<= O(1)) have decayed by 0.888^200 = 5e-11.
    let inner = n / 10..n - n / 10;
    let pass: Vec<f64> = (0..n).map(|k| wave(&comps[..2], k, &|_| 1.0)).collect();
    let y = filtered(&f, &pass);
    // 1 - gain = r/(1+r) <= r = (tan(pi f/fs)/tan(pi fc/fs))^(2N) <= (f/fc)^(2N).
    let bound: f64 = comps[..2]
        .iter()
        .map(|&(fr, a, _)| a * (fr / fc).powi(2 * order as i32))
        .sum();
    let err = max_abs(inner.clone().map(|k| y[k] - pass[k]));
    assert!(err <= bound + 1e-10, "{err} > {bound}");
    assert!(
        err > 0.5 * bound,
        "{err}: the 12 Hz component must be attenuated by ~(12/50)^8"
    );
    // With a component far above the cutoff, every component is scaled by gain(f).
    let all: Vec<f64> = (0..n).map(|k| wave(&comps, k, &|_| 1.0)).collect();
    let y = filtered(&f, &all);
    assert!(f.gain(200.0) < 1e-5);
    let err = max_abs(inner.map(|k| y[k] - wave(&comps, k, &|fr| f.gain(fr))));
    assert!(err < 1e-9, "{err}");
}

#[test]
fn constant_and_ramp_pass_to_rounding() {
    // Rounding per operation is amplified by the recursion by at most ~1/(1 - |p|)^2
    // (~7e3 for the slowest pole at fc = fs/200, |p| = 0.988), over 2 passes of 4 sections:
    // ~1e4 * 8 * 1e-16 ~ 1e-11 of the signal's size; 1e-10 is that with margin.
    // (scipy's sosfiltfilt, which starts from a constant state, misses the ramp by 0.048.)
    for order in [2, 4, 6, 8] {
        for fc in [5.0, 50.0] {
            let f = ZeroPhaseLowPass::butterworth(order, fc, FS).unwrap();
            for n in [1, 2, 5, 40, 1000] {
                let c = vec![3.7; n];
                assert!(max_abs(filtered(&f, &c).iter().map(|v| v - 3.7)) < 1e-10 * 3.7);
                let ramp: Vec<f64> = (0..n).map(|k| 0.3 + 0.7 * k as f64 / 1000.0).collect();
                let err = max_abs(filtered(&f, &ramp).iter().zip(&ramp).map(|(a, b)| a - b));
                assert!(err < 1e-10, "order {order} fc {fc} n {n}: ramp error {err}");
            }
        }
    }
}

#[test]
fn zero_phase_keeps_symmetric_pulse_peak() {
    let (n, m) = (1001, 500);
    let x: Vec<f64> = (0..n)
        .map(|k| (-(((k as f64 - m as f64) / 20.0).powi(2)) / 2.0).exp())
        .collect();
    let y = filtered(&ZeroPhaseLowPass::butterworth(4, 20.0, FS).unwrap(), &x);
    let peak = (0..n).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
    assert_eq!(peak, m);
    assert!(
        y[m] < x[m] && y[m] > 0.5,
        "the pulse is smoothed, not lost: {}",
        y[m]
    );
    // Far from the edges H^T H commutes with reversal, so the output is symmetric to rounding.
    assert!(max_abs((1..300).map(|k| y[m + k] - y[m - k])) < 1e-12);
}

#[test]
fn derivative_is_exact_for_quartics_and_errs_by_h4_on_quintics() {
    let (h, n) = (0.01, 60);
    let t: Vec<f64> = (0..n).map(|k| 0.3 + k as f64 * h).collect();
    let mut d = vec![0.0; n];
    let quartic = |t: f64| 1.5 - 2.0 * t + 0.7 * t * t - 1.1 * t.powi(3) + 0.4 * t.powi(4);
    let quartic_d = |t: f64| -2.0 + 1.4 * t - 3.3 * t * t + 1.6 * t.powi(3);
    let x: Vec<f64> = t.iter().map(|&t| quartic(t)).collect();
    derivative(&x, h, &mut d).unwrap();
    // Rounding: |x| <= 3, stencil weights sum 18/12, / h: 3 * 1.5 * 2e-16 / 0.01 ~ 1e-13.
    assert!(max_abs((2..n - 2).map(|k| d[k] - quartic_d(t[k]))) < 1e-11);
    // The 3-point and one-sided formulas are exact for quadratics (all k).
    let x: Vec<f64> = t.iter().map(|&t| 1.0 + t - 2.0 * t * t).collect();
    derivative(&x, h, &mut d).unwrap();
    assert!(max_abs((0..n).map(|k| d[k] - (1.0 - 4.0 * t[k]))) < 1e-11);
    // x = t^5: the error -h^4 x^(5)/30 = -4 h^4 is exact (x^(6) = 0).
    let x: Vec<f64> = t.iter().map(|&t| t.powi(5)).collect();
    derivative(&x, h, &mut d).unwrap();
    assert!(max_abs((2..n - 2).map(|k| d[k] - 5.0 * t[k].powi(4) + 4.0 * h.powi(4))) < 1e-11);
}

#[test]
fn derivative_error_of_sine_is_omega_h_to_the_fourth_over_30() {
    // (8 sin a - sin 2a)/(6a) = 1 - a^4/30 + a^6/252: at a = omega h = 0.126 the second term
    // is 0.2% of the first; rounding (~1e-14 / (omega * 0.5)) is negligible; 1% tolerance.
    let (omega, h, n) = (TAU * 2.0, 0.01, 200);
    let a = omega * h;
    let x: Vec<f64> = (0..n).map(|k| (omega * k as f64 * h).sin()).collect();
    let mut d = vec![0.0; n];
    derivative(&x, h, &mut d).unwrap();
    let mut checked = 0;
    for k in 2..n - 2 {
        let exact = omega * (omega * k as f64 * h).cos();
        if exact.abs() > 0.5 * omega {
            let rel = (d[k] - exact) / exact;
            assert!(
                (rel / (-a.powi(4) / 30.0) - 1.0).abs() < 0.01,
                "k {k}: {rel}"
            );
            checked += 1;
        }
    }
    assert!(checked > n / 2);
}

#[test]
fn hold_average_is_what_derivative_sees_for_a_held_torque() {
    // Double integrator qdd = tau(t), tau[j] held on [t_j, t_j+1): qd_j = qd_0 + h sum_{i<j} tau_i.
    // Dyadic case: h = 2^-10, tau = multiples of 1/8: qd is exact, both sides are one correctly
    // rounded division of the same exact number (or exact), so they agree bit for bit.
    let n = 300;
    let h = 1.0 / 1024.0;
    let tau: Vec<f64> = (0..n).map(|j| ((j * 37 % 17) as f64 - 8.0) / 8.0).collect();
    let mut qd = vec![0.5; n];
    for j in 1..n {
        qd[j] = qd[j - 1] + h * tau[j - 1];
    }
    let (mut d, mut avg) = (vec![0.0; n], vec![0.0; n]);
    derivative(&qd, h, &mut d).unwrap();
    hold_average(&tau, &mut avg).unwrap();
    assert_eq!(d, avg);
    assert!(
        avg.iter().zip(&tau).any(|(a, t)| a != t),
        "the average is not the torque itself"
    );
    // Generic case, h = 1 ms, Gaussian torques: qd_j carries <= j eps (|qd| + h |tau|) of
    // summation rounding; the stencils (sum |w| <= 4, at the ends) over h turn that into
    // <= 4 n eps (max|qd| + h max|tau|) / h, plus the final divisions' eps 8 max|tau|.
    let (n, h) = (2000, 1e-3);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let tau: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
    let mut qd = vec![0.1; n];
    for j in 1..n {
        qd[j] = qd[j - 1] + h * tau[j - 1];
    }
    let (mut d, mut avg) = (vec![0.0; n], vec![0.0; n]);
    derivative(&qd, h, &mut d).unwrap();
    hold_average(&tau, &mut avg).unwrap();
    let (q, tm) = (max_abs(qd.iter().copied()), max_abs(tau.iter().copied()));
    let bound = f64::EPSILON * (4.0 * n as f64 * (q + h * tm) / h + 8.0 * tm);
    assert!(max_abs(d.iter().zip(&avg).map(|(a, b)| a - b)) <= bound);
}

#[test]
fn uniform_grid_and_resample() {
    // Even log: the grid is the time stamps, and resample copies.
    let t: Vec<f64> = (0..500).map(|k| 0.25 + k as f64 * 1e-3).collect();
    let x: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
    let g = uniform_grid(&t).unwrap();
    assert!(!g.uneven && g.len == t.len() && g.t0 == t[0] && (g.h - 1e-3).abs() < 1e-15);
    let mut out = vec![0.0; g.len];
    resample(&t, &x, &g, &mut out).unwrap();
    assert_eq!(out, x);
    // One dropped sample: median step kept, one more grid point than samples.
    let dropped: Vec<f64> = t
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != 100)
        .map(|(_, t)| *t)
        .collect();
    let g = uniform_grid(&dropped).unwrap();
    assert!(g.uneven && g.len == t.len() && (g.h - 1e-3).abs() < 1e-15);
    // Jittered stamps t_k = h (k + 0.3 sin 1.7k) (intervals in [0.4h, 1.6h]), x = sin(2 pi t):
    // the error is <= x''''/24 * 1.5 H^4 (see `resample`) and falls like h^4 (>= 8x per halving).
    let omega = TAU;
    let err_for = |h: f64| {
        let t: Vec<f64> = (0..(2.0 / h) as usize)
            .map(|k| h * (k as f64 + 0.3 * (1.7 * k as f64).sin()))
            .collect();
        let x: Vec<f64> = t.iter().map(|t| (omega * t).sin()).collect();
        let g = uniform_grid(&t).unwrap();
        assert!(g.uneven);
        let mut out = vec![0.0; g.len];
        resample(&t, &x, &g, &mut out).unwrap();
        let big_h = t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        let err = max_abs((0..g.len).map(|k| out[k] - (omega * g.time(k)).sin()));
        assert!(
            err <= omega.powi(4) / 24.0 * 1.5 * big_h.powi(4),
            "h {h}: {err}"
        );
        err
    };
    let (e1, e2) = (err_for(0.02), err_for(0.01));
    assert!(e1 / e2 > 8.0, "{e1} / {e2}: not fourth order");
}

#[test]
fn bad_inputs_are_errors() {
    let t: Vec<f64> = (0..32).map(|k| k as f64 * 1e-3).collect();
    let mut bad = t.clone();
    bad[5] = bad[4];
    let e = uniform_grid(&bad).unwrap_err();
    assert!(
        matches!(&e, IdentError::Config { field, .. } if field == "t[5]"),
        "{e}"
    );
    assert!(e.to_string().contains("t[4]"));
    bad[5] = f64::NAN;
    assert!(matches!(uniform_grid(&bad), Err(IdentError::Config { field, .. }) if field == "t[5]"));
    assert!(matches!(
        uniform_grid(&t[..15]),
        Err(IdentError::Length { .. })
    ));
    let g = uniform_grid(&t).unwrap();
    let mut out = vec![0.0; g.len];
    assert!(
        matches!(resample(&t, &t[1..], &g, &mut out), Err(IdentError::Length { what, .. }) if what == "x")
    );
    assert!(
        matches!(resample(&t, &t, &g, &mut out[1..]), Err(IdentError::Length { what, .. }) if what == "out")
    );
    let far = Grid {
        len: g.len + 5,
        ..g
    };
    assert!(resample(&t, &t, &far, &mut vec![0.0; far.len]).is_err());
    let designs = [
        (3, 10.0, FS, "order"),
        (10, 10.0, FS, "order"),
        (4, 500.0, FS, "cutoff_hz"),
        (4, 0.0, FS, "cutoff_hz"),
        (4, f64::NAN, FS, "cutoff_hz"),
        (4, 10.0, 0.0, "sample_rate_hz"),
    ];
    for (order, fc, fs, name) in designs {
        let e = ZeroPhaseLowPass::butterworth(order, fc, fs).unwrap_err();
        assert!(
            matches!(&e, IdentError::Config { field, .. } if field == name),
            "{e}"
        );
    }
    let mut x = t.clone();
    x[3] = f64::INFINITY;
    assert!(matches!(
        resample(&t, &x, &g, &mut out),
        Err(IdentError::Numerical { .. })
    ));
    assert!(resample(&bad, &t, &g, &mut out).is_err());
    let f = ZeroPhaseLowPass::butterworth(DEFAULT_ORDER, 10.0, FS).unwrap();
    assert!(
        matches!(f.apply(&t, &mut out[..3]), Err(IdentError::Length { what, .. }) if what == "out")
    );
    assert!(f.apply(&[], &mut []).is_err());
    assert!(matches!(
        f.apply(&bad, &mut out),
        Err(IdentError::Numerical { .. })
    ));
    let mut d = vec![0.0; 32];
    assert!(derivative(&t, 0.0, &mut d).is_err() && derivative(&t, f64::NAN, &mut d).is_err());
    assert!(
        derivative(&t, 1e-3, &mut d[1..]).is_err()
            && derivative(&t[..2], 1e-3, &mut d[..2]).is_err()
    );
    assert!(hold_average(&t, &mut d[1..]).is_err() && hold_average(&t[..2], &mut d[..2]).is_err());
}
