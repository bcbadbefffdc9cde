//! Distribution quantiles shared by the change detector and the estimators' innovation gate.

/// The upper standard normal quantile `z` with `P(Z > z) = p`, 0 < p < 1 (P. J. Acklam's
/// rational approximation: relative error below 1.2e-9).
pub fn normal_upper_quantile(p: f64) -> f64 {
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    // Lower-tail quantile of q = 1 - p, computed from the tail that is small.
    let (a, b, c, d) = (
        [
            -3.969683028665376e1,
            2.209460984245205e2,
            -2.759285104469687e2,
            1.38357751867269e2,
            -3.066479806614716e1,
            2.506628277459239,
        ],
        [
            -5.447609879822406e1,
            1.615858368580409e2,
            -1.556989798598866e2,
            6.680131188771972e1,
            -1.328068155288572e1,
        ],
        [
            -7.784894002430293e-3,
            -3.223964580411365e-1,
            -2.400758277161838,
            -2.549732539343734,
            4.374664141464968,
            2.938163982698783,
        ],
        [
            7.784695709041462e-3,
            3.224671290700398e-1,
            2.445134137142996,
            3.754408661907416,
        ],
    );
    let tail = |r: f64| {
        let q = (-2.0 * r.ln()).sqrt();
        (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5])
            / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0)
    };
    // The lower-tail quantile of 1 - p, i.e. z itself.
    let lo = 1.0 - p;
    if p < 0.02425 {
        -tail(p)
    } else if lo < 0.02425 {
        tail(lo)
    } else {
        let q = lo - 0.5;
        let r = q * q;
        (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q
            / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0)
    }
}

/// The upper quantile `x` of the chi-square distribution with `m` degrees of freedom,
/// `P(X > x) = p`: exact for `m = 1` (`z(p / 2)^2`) and `m = 2` (`-2 ln p`), else Wilson and
/// Hilferty's cube-root normal approximation (1931), `x = m (1 - 2 / (9 m) + z sqrt(2 / (9
/// m)))^3` with `z` the upper normal quantile of `p` (within 2 % of the exact value for
/// `m >= 3` and `p` in `[1e-3, 0.1]`; above it, so refusing less, for smaller `p`: +7 % at
/// `m = 3`, `p = 1e-6`).
pub fn chi_square_upper_quantile(p: f64, m: usize) -> f64 {
    match m {
        0 | 1 => normal_upper_quantile(0.5 * p).powi(2),
        2 => -2.0 * p.clamp(f64::MIN_POSITIVE, 1.0).ln(),
        _ => {
            let m = m as f64;
            let c = 2.0 / (9.0 * m);
            let z = normal_upper_quantile(p);
            m * (1.0 - c + z * c.sqrt()).max(0.0).powi(3)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against tabulated chi-square quantiles (Abramowitz and Stegun, Table 26.8).
    #[test]
    fn chi_square_quantiles_match_the_tables() {
        for (p, m, exact) in [
            (1e-3, 1, 10.828),
            (1e-3, 2, 13.816),
            (1e-3, 3, 16.266),
            (1e-3, 7, 24.322),
            (1e-3, 9, 27.877),
            (1e-3, 4, 18.467),
            (1e-2, 3, 11.345),
            (0.05, 6, 12.592),
        ] {
            let x = chi_square_upper_quantile(p, m);
            let tol = if m <= 2 { 1e-3 } else { 0.02 };
            assert!((x / exact - 1.0).abs() < tol, "p {p} m {m}: {x} vs {exact}");
        }
    }
}
