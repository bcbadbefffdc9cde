//! `sacm_core::sin_cos::sin_cos` against the C library's `sin_cos`: within 2 ulp on random
//! arguments (1 ulp for all but about 0.02 %, the 2 ulp at large arguments where the
//! reduction rounds twice), within rounding next to the multiples of pi/2 where the reduction cancels,
//! exact symmetries, and the library's own result outside the reduced range.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sacm_core::sin_cos::{sin_cos, sin_cos_n};

/// Distance of `a` from `b` in units in the last place (representable doubles between them).
fn ulps(a: f64, b: f64) -> u64 {
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

#[test]
fn within_two_ulp_of_the_c_library_on_random_arguments() {
    let mut r = ChaCha8Rng::seed_from_u64(1);
    let (mut worst_ulp, mut worst_abs, mut over_one) = (0u64, 0.0f64, 0usize);
    for i in 0..4_000_000 {
        let range = [4.0, 50.0, 1000.0, 7.9e5][i % 4];
        let x: f64 = r.random_range(-range..range);
        let (s, c) = sin_cos(x);
        let (sl, cl) = x.sin_cos();
        // Relative to the value where it is not small (near a zero both sides carry the
        // reduction's absolute error).
        for (a, b) in [(s, sl), (c, cl)] {
            if b.abs() > 1e-3 {
                let u = ulps(a, b);
                worst_ulp = worst_ulp.max(u);
                over_one += usize::from(u > 1);
            }
            worst_abs = worst_abs.max((a - b).abs());
        }
    }
    eprintln!(
        "largest difference: {worst_ulp} ulp ({over_one} of 8e6 values over 1 ulp), {worst_abs:e} absolute"
    );
    assert!(worst_ulp <= 2, "{worst_ulp} ulp");
    assert!(over_one < 4_000, "{over_one} values over 1 ulp");
    assert!(worst_abs <= 2.3e-16, "{worst_abs:e}");
}

#[test]
fn accurate_next_to_the_multiples_of_half_pi() {
    let h = std::f64::consts::FRAC_PI_2;
    let mut worst = 0.0f64;
    for k in -2000i32..=2000 {
        let x0 = k as f64 * h;
        for d in [-1e-9, -1e-14, 0.0, 1e-14, 1e-9] {
            let x = x0 + d;
            let (s, c) = sin_cos(x);
            let (sl, cl) = x.sin_cos();
            worst = worst.max((s - sl).abs()).max((c - cl).abs());
        }
    }
    eprintln!("largest absolute difference next to k pi/2: {worst:e}");
    assert!(worst <= 2.3e-16, "{worst:e}");
}

#[test]
fn exact_symmetries_and_special_values() {
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
    assert!(sin_cos(-0.0).0.is_sign_negative());
    let mut r = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100_000 {
        let x: f64 = r.random_range(-100.0..100.0);
        let (s, c) = sin_cos(x);
        let (sn, cn) = sin_cos(-x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            ((-sn).to_bits(), cn.to_bits()),
            "x = {x}"
        );
        assert!((s * s + c * c - 1.0).abs() <= 4.0 * f64::EPSILON, "x = {x}");
    }
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "{x}");
    }
    // Outside the reduced range the C library's value, bit for bit.
    for x in [8.0e5 + 1.0, -3.7e7, 1e300] {
        assert_eq!(sin_cos(x), x.sin_cos(), "{x}");
    }
}

/// `sin_cos_n` (the lanes the kernels and trajectories use) is `sin_cos` lane by lane, bit for
/// bit: both quadrant fix-ups, the sign of zero, and lanes past the reduced range or NaN
/// mixed with ordinary ones.
#[test]
fn sin_cos_n_equals_sin_cos_in_every_lane() {
    let mut r = ChaCha8Rng::seed_from_u64(3);
    let special = [
        0.0,
        -0.0,
        1e-300,
        -3e-9,
        8.0e5 + 1.0,
        -2e7,
        f64::NAN,
        f64::INFINITY,
    ];
    let draw = |r: &mut ChaCha8Rng| -> f64 {
        if r.random_range(0..10) == 0 {
            special[r.random_range(0..special.len())]
        } else {
            let range = [4.0, 50.0, 1000.0, 7.9e5][r.random_range(0..4)];
            r.random_range(-range..range)
        }
    };
    let same = |x: f64, s: f64, c: f64| {
        let (s1, c1) = sin_cos(x);
        assert!(
            s.to_bits() == s1.to_bits() && c.to_bits() == c1.to_bits()
                || (x.is_nan() || x.is_infinite()) && s.is_nan() && c.is_nan(),
            "x = {x:e}: ({s:e}, {c:e}) against ({s1:e}, {c1:e})"
        );
    };
    for _ in 0..200_000 {
        let x2 = [draw(&mut r), draw(&mut r)];
        let (s, c) = sin_cos_n(x2);
        (0..2).for_each(|i| same(x2[i], s[i], c[i]));
        let x3 = [draw(&mut r), draw(&mut r), draw(&mut r)];
        let (s, c) = sin_cos_n(x3);
        (0..3).for_each(|i| same(x3[i], s[i], c[i]));
        let x4 = [draw(&mut r), draw(&mut r), draw(&mut r), draw(&mut r)];
        let (s, c) = sin_cos_n(x4);
        (0..4).for_each(|i| same(x4[i], s[i], c[i]));
    }
}
