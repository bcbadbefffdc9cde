//! A priori bounds on the estimates (Section 4.5) and how they are enforced.
//!
//! - `Reset` (the thesis): a component that leaves `[lower, upper]` is set back to its reset
//!   value (the estimate the current adaptation started from). Bounded, but a jump.
//! - `Project` (the default): the update is projected onto the box, `theta_i <- clamp(theta_i)`.
//!   For a diagonal adaptation gain this is the exact Euclidean = Gamma-metric projection of
//!   the step, so the Lyapunov argument of the unbounded law is kept (the parameter error
//!   can only decrease in the Gamma^-1 norm) and the estimate never jumps.

use crate::signals::ControlError;

/// How the bounds act.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum BoundsMode {
    None,
    Reset,
    Project,
}

/// Box bounds on `theta`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub mode: BoundsMode,
}

impl Bounds {
    /// No bounds on `p` parameters.
    pub fn unbounded(p: usize) -> Self {
        Self {
            lower: vec![f64::NEG_INFINITY; p],
            upper: vec![f64::INFINITY; p],
            mode: BoundsMode::None,
        }
    }

    /// Bounds named by parameter: `(name, lower, upper)` for entries of `names`; the others
    /// stay unbounded. Errors name the offending entry.
    pub fn named(
        names: &[String],
        entries: &[(String, f64, f64)],
        mode: BoundsMode,
    ) -> Result<Self, ControlError> {
        let mut b = Self::unbounded(names.len());
        b.mode = mode;
        for (k, (name, lo, hi)) in entries.iter().enumerate() {
            let i = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| ControlError::Config {
                    field: format!("bounds[{k}].param"),
                    value: format!("'{name}'"),
                    expected: format!("one of the estimated parameters: {}", names.join(", ")),
                })?;
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(ControlError::Config {
                    field: format!("bounds[{k}] ({name})"),
                    value: format!("lower {lo}, upper {hi}"),
                    expected: "lower <= upper".into(),
                });
            }
            b.lower[i] = *lo;
            b.upper[i] = *hi;
        }
        Ok(b)
    }

    /// Enforces the bounds on `theta`; returns how many components were acted on.
    pub fn enforce(&self, theta: &mut [f64], reset_to: &[f64]) -> usize {
        let mut acted = 0;
        if self.mode == BoundsMode::None {
            return 0;
        }
        for i in 0..theta.len() {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if theta[i] < lo || theta[i] > hi || theta[i].is_nan() {
                acted += 1;
                theta[i] = match self.mode {
                    BoundsMode::Reset => reset_to[i].clamp(lo, hi),
                    _ => {
                        if theta[i] > hi {
                            hi
                        } else {
                            lo
                        }
                    }
                };
            }
        }
        acted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reset_and_projection_differ() {
        let names = vec!["a".to_string(), "b".to_string()];
        let e = [("a".to_string(), 0.0, 1.0)];
        let reset = Bounds::named(&names, &e, BoundsMode::Reset).unwrap();
        let proj = Bounds::named(&names, &e, BoundsMode::Project).unwrap();
        let mut t = [1.5, 9.0];
        assert_eq!(reset.enforce(&mut t, &[0.3, 0.0]), 1);
        assert_eq!(t, [0.3, 9.0]);
        let mut t = [1.5, 9.0];
        assert_eq!(proj.enforce(&mut t, &[0.3, 0.0]), 1);
        assert_eq!(t, [1.0, 9.0]);
    }

    #[test]
    fn bad_bounds_are_named() {
        let names = vec!["link3.m".to_string()];
        let e = Bounds::named(&names, &[("link3.m".into(), 2.0, 1.0)], BoundsMode::Reset)
            .unwrap_err()
            .to_string();
        assert!(e.contains("link3.m") && e.contains("lower <= upper"), "{e}");
        let e = Bounds::named(&names, &[("link9.m".into(), 0.0, 1.0)], BoundsMode::Reset)
            .unwrap_err()
            .to_string();
        assert!(e.contains("link9.m") && e.contains("link3.m"), "{e}");
    }
}
