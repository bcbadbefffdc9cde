//! What passes between the parts of a control loop, below both control and estimation: the
//! measurement, the reference, the torque applied over the last period, their length checks
//! and the parts' error type. (Control uses estimation; both use these, so neither imports
//! the other for them.)

use thiserror::Error;

use crate::dynamics::DynError;

/// What the sensors deliver at a control instant.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// Joint accelerations, when the scenario grants them (the thesis assumes so).
    pub qdd: Option<&'a [f64]>,
    /// The torque the actuators applied over the control period that just ended (motor
    /// currents), when known; `None` at the first instant.
    pub tau: Option<&'a [f64]>,
}

/// The desired motion at a control instant.
#[derive(Clone, Copy, Debug)]
pub struct Reference<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub qdd: &'a [f64],
}

/// Errors of controller construction and stepping.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ControlError {
    #[error("{field} is {value}, expected {expected}")]
    Config {
        field: String,
        value: String,
        expected: String,
    },
    #[error(transparent)]
    Dynamics(#[from] DynError),
    /// A matrix a step needs is not positive definite (no allocation on this path).
    #[error("{what} is not positive definite")]
    NotPositiveDefinite { what: &'static str },
    /// A step came at an instant that is not one period after the previous step (a missed
    /// deadline or a repeated instant; see `control::Periodic`).
    #[error("step at t = {t} s came {elapsed} s after the previous one, expected the next slot of the {expected} s schedule (within half a period)")]
    Period { t: f64, elapsed: f64, expected: f64 },
    /// A slice passed to a step has the wrong length (no allocation on this path).
    #[error("{what} has {len} entries, expected {expected} (one per joint)")]
    Length {
        what: &'static str,
        len: usize,
        expected: usize,
    },
}

/// Checks the lengths of a step's slices against the controller's `n` joints: the
/// measurement's `q`, `qd` (and `qdd`, `tau` when given), the reference's `q`, `qd`, `qdd`
/// and the output `tau`. Allocates nothing, also when it fails.
pub fn check_step(
    n: usize,
    y: &Measurement,
    r: &Reference,
    tau: &[f64],
) -> Result<(), ControlError> {
    let slices: [(&'static str, Option<&[f64]>); 8] = [
        ("measurement.q", Some(y.q)),
        ("measurement.qd", Some(y.qd)),
        ("measurement.qdd", y.qdd),
        ("measurement.tau", y.tau),
        ("reference.q", Some(r.q)),
        ("reference.qd", Some(r.qd)),
        ("reference.qdd", Some(r.qdd)),
        ("tau", Some(tau)),
    ];
    check_lengths(n, &slices)
}

/// Each given slice has `n` entries, or a [`ControlError::Length`] naming the first that has
/// not (`None`: not given, not checked). Allocates nothing, also when it fails.
pub fn check_lengths(
    n: usize,
    slices: &[(&'static str, Option<&[f64]>)],
) -> Result<(), ControlError> {
    for &(what, v) in slices {
        if let Some(v) = v {
            if v.len() != n {
                return Err(ControlError::Length {
                    what,
                    len: v.len(),
                    expected: n,
                });
            }
        }
    }
    Ok(())
}

/// The torque applied over the control period that just ended: the measured one when the
/// caller provides it ([`Measurement::tau`]), else the last command (none before the first).
#[derive(Clone, Debug)]
pub(crate) struct AppliedTorque {
    last: Vec<f64>,
    have: bool,
}

impl AppliedTorque {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            last: vec![0.0; n],
            have: false,
        }
    }
    pub(crate) fn get<'a>(&'a self, y: &Measurement<'a>) -> Option<&'a [f64]> {
        y.tau.or(if self.have {
            Some(&self.last[..])
        } else {
            None
        })
    }
    /// Records this period's command.
    pub(crate) fn record(&mut self, tau: &[f64]) {
        self.last.copy_from_slice(tau);
        self.have = true;
    }
    pub(crate) fn len(&self) -> usize {
        self.last.len()
    }
    pub(crate) fn forget(&mut self) {
        self.have = false;
    }
}

/// Checks a per-joint gain vector: length `n`, every entry finite and `> 0` (or `>= 0` when
/// `allow_zero`).
pub fn check_gains(field: &str, v: &[f64], n: usize, allow_zero: bool) -> Result<(), ControlError> {
    if v.len() != n {
        return Err(ControlError::Config {
            field: field.into(),
            value: format!("{} entries", v.len()),
            expected: format!("{n} (one per joint)"),
        });
    }
    for (i, &x) in v.iter().enumerate() {
        let ok = x.is_finite() && if allow_zero { x >= 0.0 } else { x > 0.0 };
        if !ok {
            return Err(ControlError::Config {
                field: format!("{field}[{i}]"),
                value: x.to_string(),
                expected: if allow_zero {
                    "a finite number >= 0".into()
                } else {
                    "a finite number > 0".into()
                },
            });
        }
    }
    Ok(())
}
