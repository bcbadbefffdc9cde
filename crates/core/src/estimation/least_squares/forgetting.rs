//! Forgetting: how old data leaves the gain (none, exponential, bounded-gain), its checks, and
//! the forgetting pole `exp(-lambda h)` of one sample.

use super::LeastSquares;
use crate::signals::ControlError;

/// How old data is forgotten.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Forgetting {
    /// Plain least squares: the gain only shrinks (no tracking of changes).
    None,
    /// Constant rate `lambda0` (1/s): winds up without excitation.
    Exponential { rate: f64 },
    /// `lambda(t) = lambda0 (1 - ||Gamma|| / k0)` (Eq. 5.38): forgets only while the gain is
    /// small, so `||Gamma|| <= k0`.
    BoundedGain { rate: f64, max_norm: f64 },
}

impl Forgetting {
    /// Checks the rates and the gain bound against `Gamma(0) = initial I` over `p`
    /// parameters.
    pub(super) fn check(self, initial: f64, p: usize) -> Result<(), ControlError> {
        let bad = |field: &str, value: f64, expected: &str| {
            Err(ControlError::Config {
                field: field.into(),
                value: value.to_string(),
                expected: expected.into(),
            })
        };
        match self {
            Forgetting::None => {}
            Forgetting::Exponential { rate } => {
                if !(rate.is_finite() && rate > 0.0) {
                    return bad("lambda0", rate, "a forgetting rate > 0 (1/s)");
                }
            }
            Forgetting::BoundedGain { rate, max_norm } => {
                if !(rate.is_finite() && rate > 0.0) {
                    return bad("lambda0", rate, "a forgetting rate > 0 (1/s)");
                }
                if !(max_norm.is_finite() && max_norm > 0.0) {
                    return bad("k0", max_norm, "a gain bound > 0");
                }
                let f0 = initial * (p as f64).sqrt();
                if f0 > max_norm {
                    return bad(
                        "gamma0",
                        initial,
                        &format!(
                            "at most k0 / sqrt(p) = {} so that ||Gamma(0)||_F <= k0",
                            max_norm / (p as f64).sqrt()
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The forgetting rate `lambda` (1/s) at the gain norm `norm`: `lambda0 (1 - norm / k0)`
    /// (never below 0) for bounded-gain forgetting.
    pub(super) fn rate(self, norm: f64) -> f64 {
        match self {
            Forgetting::None => 0.0,
            Forgetting::Exponential { rate } => rate,
            Forgetting::BoundedGain { rate, max_norm } => (rate * (1.0 - norm / max_norm)).max(0.0),
        }
    }
}

impl LeastSquares {
    /// Checks that one forgetting step cannot overshoot the bound: `lambda0 h <= 1`.
    pub fn check_period(&self, h: f64) -> Result<(), ControlError> {
        let rate = match self.cfg.forgetting {
            Forgetting::None => return Ok(()),
            Forgetting::Exponential { rate } | Forgetting::BoundedGain { rate, .. } => rate,
        };
        if rate * h > 1.0 {
            return Err(ControlError::Config {
                field: "lambda0".into(),
                value: rate.to_string(),
                expected: format!("<= 1 / period = {}", 1.0 / h),
            });
        }
        Ok(())
    }
}

/// `exp(-x)` for `x >= 0`: below 1e-2 by its Taylor series to `x^6` (truncation below
/// `x^7 / 5040 < 2e-18`, under the rounding of the result), else `f64::exp`. The forgetting
/// pole `exp(-lambda h)` is evaluated every sample with `lambda h` typically ~1e-3.
#[inline]
pub(super) fn exp_neg(x: f64) -> f64 {
    if (0.0..1e-2).contains(&x) {
        1.0 - x
            * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0 - x / 720.0)))))
    } else {
        (-x).exp()
    }
}

#[cfg(test)]
mod exp_tests {
    #[test]
    fn series_matches_exp() {
        for k in 0..2000 {
            let x = k as f64 * 1e-5;
            let (a, b) = (super::exp_neg(x), (-x).exp());
            assert!((a - b).abs() <= 2.0 * f64::EPSILON * b, "{x}: {a} vs {b}");
        }
        assert_eq!(super::exp_neg(0.5), (-0.5f64).exp());
    }
}
