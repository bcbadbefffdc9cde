//! `(sin x, cos x)` together, inlined, for the joint angles of every recursion and for the
//! harmonic trajectories: the simulator evaluates about twenty per control step, and the C
//! library's `sincos` is an out-of-line call with a general range reduction.
//!
//! Method: Cody-Waite reduction `x = k pi/2 + r`, `|r| <= pi/4`, with `pi/2` split into three
//! parts of 33, 33 and 53 bits (`k P1` and `k P2` are exact for `|k| < 2^20`), then the
//! Taylor series of `sin r` to `r^17` and of `cos r` to `r^16` (truncation below `1e-19`),
//! evaluated in Estrin's scheme, and the quadrant `k mod 4`. `cos r = w + ((1 - w) - r^2/2 +
//! ...)` with `w = 1 - r^2/2` keeps the rounding of `1 - r^2/2`. For `|x| > 8e5` (or `x` not
//! finite) the C library's `sin_cos` is used. Accuracy (`tests/sin_cos.rs`, 4e6 random
//! arguments up to `|x| < 8e5`): within 2 ulp of the C library's result (1 ulp for all but
//! about 0.02 %, at large arguments where the reduction rounds twice) and `1.2e-16`
//! absolute; the result is the same on every platform (no library in the loop).

/// The three parts of `pi/2` (33 + 33 + 53 bits).
const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_795_950_6e-21;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `1.5 * 2^52`: adding and subtracting it rounds to the nearest integer (ties to even).
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Beyond this the reduction's `k` passes `2^19`; the C library takes over.
const REDUCED_RANGE: f64 = 8.0e5;
/// `2^-27`: below it `x - x^3/6` rounds to `x` (and `1 - x^2/2` to 1).
const TINY: f64 = 7.450_580_596_923_828e-9;
/// `(-1)^k / (2k + 3)!`, k = 0..7: the sine series after `r`.
const S: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];
/// `(-1)^k / (2k + 4)!`, k = 0..6: the cosine series after `1 - r^2/2`.
const C: [f64; 7] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // Also taken by NaN and the infinities.
    if x.is_nan() || x.abs() > REDUCED_RANGE {
        return x.sin_cos();
    }
    let ([quadrant], [s], [c]) = reduced(&[x]);
    match quadrant & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `sin` and `cos` of `N` angles at once: per lane exactly [`sin_cos`] (the same operations),
/// one operation at a time across the lanes and without branches, so that they run in SIMD
/// registers (two or four angles take about half the time of one by one); a lane past the
/// reduced range (or NaN) sends all of them to [`sin_cos`].
#[inline(always)]
pub fn sin_cos_n<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    use std::array::from_fn as lanes;
    if x.iter().any(|v| v.is_nan() || v.abs() > REDUCED_RANGE) {
        let sc: [(f64, f64); N] = lanes(|i| sin_cos(x[i]));
        return (lanes(|i| sc[i].0), lanes(|i| sc[i].1));
    }
    let (quadrant, sr, cr) = reduced(&x);
    // Quadrant k mod 4 = 0, 1, 2, 3: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
    let swap: [u64; N] = lanes(|i| (quadrant[i] & 1).wrapping_neg());
    let a: [u64; N] = lanes(|i| (sr[i].to_bits() & !swap[i]) | (cr[i].to_bits() & swap[i]));
    let b: [u64; N] = lanes(|i| (cr[i].to_bits() & !swap[i]) | (sr[i].to_bits() & swap[i]));
    (
        lanes(|i| f64::from_bits(a[i] ^ ((quadrant[i] & 2) << 62))),
        lanes(|i| f64::from_bits(b[i] ^ ((quadrant[i].wrapping_add(1) & 2) << 62))),
    )
}

/// For `|x| <= REDUCED_RANGE`: the bits holding `k mod 4`, `sin r` and `cos r`, one
/// operation at a time across the lanes.
#[inline(always)]
fn reduced<const N: usize>(x: &[f64; N]) -> ([u64; N], [f64; N], [f64; N]) {
    use std::array::from_fn as lanes;
    let t: [f64; N] = lanes(|i| x[i] * TWO_OVER_PI + ROUND);
    let k: [f64; N] = lanes(|i| t[i] - ROUND);
    let r: [f64; N] = lanes(|i| ((x[i] - k[i] * P1) - k[i] * P2) - k[i] * P3);
    let z: [f64; N] = lanes(|i| r[i] * r[i]);
    let z2: [f64; N] = lanes(|i| z[i] * z[i]);
    let z4: [f64; N] = lanes(|i| z2[i] * z2[i]);
    let ps: [f64; N] = lanes(|i| {
        (S[0] + S[1] * z[i])
            + z2[i] * (S[2] + S[3] * z[i])
            + z4[i] * ((S[4] + S[5] * z[i]) + z2[i] * (S[6] + S[7] * z[i]))
    });
    let pc: [f64; N] = lanes(|i| {
        (C[0] + C[1] * z[i])
            + z2[i] * (C[2] + C[3] * z[i])
            + z4[i] * ((C[4] + C[5] * z[i]) + z2[i] * C[6])
    });
    let hz: [f64; N] = lanes(|i| 0.5 * z[i]);
    let w: [f64; N] = lanes(|i| 1.0 - hz[i]);
    // The low bits of `t` hold `k mod 4` (`ROUND`'s own low bits are zero).
    // Below 2^-27, sin x = x to rounding: the select keeps the sign of a zero.
    (
        lanes(|i| t[i].to_bits()),
        lanes(|i| {
            if x[i].abs() < TINY {
                x[i]
            } else {
                r[i] + r[i] * z[i] * ps[i]
            }
        }),
        lanes(|i| w[i] + (((1.0 - w[i]) - hz[i]) + z2[i] * pc[i])),
    )
}
