//! The configuration of the adaptive computed-torque laws and its checks (with the options
//! every adaptive law shares).

use crate::control::{check_gains, ControlError};
use crate::estimation::Bounds;

/// The adaptation signal.
#[derive(Clone, Debug, PartialEq)]
pub enum AdaptationSignal {
    /// The thesis: `Omega x` of Eq. 4.55 from the diagonals of `P_A`, `P_B`.
    Thesis { p_a: Vec<f64>, p_b: Vec<f64> },
    /// Craig-Hsu-Sastry: `edot + psi e`.
    CraigHsuSastry { psi: Vec<f64> },
}

/// Where the acceleration in the regressor comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AccelerationSource {
    Measured,
    /// Filtered derivative of the velocity, bandwidth in rad/s.
    Filtered {
        bandwidth: f64,
    },
}

/// Configuration, fixed at construction.
#[derive(Clone, Debug)]
pub struct AdaptiveConfig {
    /// Servo natural frequencies `lambda_i`, rad/s.
    pub lambda: Vec<f64>,
    pub signal: AdaptationSignal,
    /// Diagonal adaptation gain, one per entry of `theta`.
    pub gamma: Vec<f64>,
    pub acceleration: AccelerationSource,
    /// Servo period, s.
    pub period: f64,
    /// Model and adaptation every this many servo periods (>= 1).
    pub adapt_every: usize,
    pub bounds: Bounds,
}

/// Checks the options shared by the adaptive laws.
pub(crate) fn check_common(
    gamma: &[f64],
    p: usize,
    period: f64,
    adapt_every: usize,
    bounds: &Bounds,
) -> Result<(), ControlError> {
    check_gains("gamma", gamma, p, true)?;
    if !(period.is_finite() && period > 0.0) {
        return Err(ControlError::Config {
            field: "period".into(),
            value: period.to_string(),
            expected: "> 0 s".into(),
        });
    }
    if adapt_every == 0 {
        return Err(ControlError::Config {
            field: "adapt_every".into(),
            value: "0".into(),
            expected: "a whole number >= 1 of servo periods".into(),
        });
    }
    if bounds.lower.len() != p {
        return Err(ControlError::Config {
            field: "bounds".into(),
            value: format!("{} entries", bounds.lower.len()),
            expected: format!("{p} (one per estimated parameter)"),
        });
    }
    Ok(())
}

impl AdaptiveConfig {
    /// Checks the configuration for `n` joints, `p` estimated parameters and a
    /// parameterization of `par_dof` joints; returns the per-joint coefficients of
    /// `sigma = ce e + ced edot`.
    pub(super) fn check(
        &self,
        n: usize,
        p: usize,
        par_dof: usize,
    ) -> Result<(Vec<f64>, Vec<f64>), ControlError> {
        check_gains("lambda", &self.lambda, n, false)?;
        check_common(&self.gamma, p, self.period, self.adapt_every, &self.bounds)?;
        let (ce, ced): (Vec<f64>, Vec<f64>) = match &self.signal {
            AdaptationSignal::Thesis { p_a, p_b } => {
                check_gains("p_a", p_a, n, false)?;
                check_gains("p_b", p_b, n, false)?;
                (0..n)
                    .map(|i| {
                        let l = self.lambda[i];
                        (4.0 * l * l * l * p_b[i], p_a[i] + 7.0 * l * l * p_b[i])
                    })
                    .unzip()
            }
            AdaptationSignal::CraigHsuSastry { psi } => {
                check_gains("psi", psi, n, false)?;
                for i in 0..n {
                    if psi[i] >= 2.0 * self.lambda[i] {
                        return Err(ControlError::Config {
                            field: format!("psi[{i}]"),
                            value: psi[i].to_string(),
                            expected: format!(
                                "< 2 lambda = {} (strictly positive real error filter)",
                                2.0 * self.lambda[i]
                            ),
                        });
                    }
                }
                (psi.clone(), vec![1.0; n])
            }
        };
        if let AccelerationSource::Filtered { bandwidth } = self.acceleration {
            if !(bandwidth.is_finite() && bandwidth > 0.0) {
                return Err(ControlError::Config {
                    field: "acceleration_filter_hz".into(),
                    value: bandwidth.to_string(),
                    expected: "a filter bandwidth > 0".into(),
                });
            }
        }
        if par_dof != n {
            return Err(ControlError::Config {
                field: "model".into(),
                value: format!("{n} dof"),
                expected: format!("{} dof (the parameterization's)", par_dof),
            });
        }
        Ok((ce, ced))
    }
}
