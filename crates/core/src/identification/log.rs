//! A robot log as the identification and the replay read it: sample times, joint positions,
//! optionally velocities, the joint torques, and optionally the reference the controller
//! followed. Reading files is the I/O layer's (`sacm_io::robot_log`); this is the checked data.

use super::IdentError;

/// How the logged torque relates to the sample times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TorqueTiming {
    /// A measurement at the sample instant (joint torque sensors, motor currents).
    #[default]
    Sampled,
    /// Held from the sample to the next (the torque a digital controller applies; what
    /// `sacm run` writes, with the disturbance the joints feel added).
    ZeroOrderHold,
}

/// Per-joint series, one `Vec` per joint in the model's joint order (SI units: rad, m, rad/s,
/// m/s, N m, N).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotLog {
    /// s, strictly increasing (samples may be unevenly spaced).
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    /// Measured velocities; `None`: differentiated from `q`.
    pub qd: Option<Vec<Vec<f64>>>,
    pub tau: Vec<Vec<f64>>,
    /// Measured accelerations (`qdd1..`), when logged (the replay hands them to the
    /// controller, as a run with acceleration sensors does).
    pub qdd: Option<Vec<Vec<f64>>>,
    /// The applied torque as the controller measured it (`tau_m1..`: what the drives report,
    /// without the disturbance the joints also feel), when logged; the replay feeds it to the
    /// estimator instead of `tau`.
    pub tau_m: Option<Vec<Vec<f64>>>,
    pub torque_timing: TorqueTiming,
    /// The reference `(q_d, qd_d, qdd_d)` the controller followed, when logged.
    pub reference: Option<[Vec<Vec<f64>>; 3]>,
}

impl RobotLog {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.len()
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Checks the shapes against a model with `n` joints and that every value is finite;
    /// errors name the column (`q3`, row 17) and what was expected.
    pub fn check(&self, n: usize) -> Result<(), IdentError> {
        let len = self.t.len();
        let series = |name: &str, s: &[Vec<f64>]| -> Result<(), IdentError> {
            if s.len() != n {
                return Err(IdentError::Length {
                    what: format!("the log's {name} columns"),
                    got: s.len(),
                    expected: format!("{n} (the model's joints)"),
                });
            }
            for (j, c) in s.iter().enumerate() {
                if c.len() != len {
                    return Err(IdentError::Length {
                        what: format!("column {name}{}", j + 1),
                        got: c.len(),
                        expected: format!("{len} (the length of t)"),
                    });
                }
                if let Some(r) = c.iter().position(|v| !v.is_finite()) {
                    return Err(IdentError::Config {
                        field: format!("{name}{}[{r}]", j + 1),
                        value: c[r].to_string(),
                        expected: "a finite number".into(),
                    });
                }
            }
            Ok(())
        };
        series("q", &self.q)?;
        if let Some(qd) = &self.qd {
            series("qd", qd)?;
        }
        series("tau", &self.tau)?;
        if let Some(v) = &self.qdd {
            series("qdd", v)?;
        }
        if let Some(v) = &self.tau_m {
            series("tau_m", v)?;
        }
        if let Some([a, b, c]) = &self.reference {
            series("q_d", a)?;
            series("qd_d", b)?;
            series("qdd_d", c)?;
        }
        Ok(())
    }

    /// Row `k`'s values of `series` into `out` (one per joint).
    pub fn row(series: &[Vec<f64>], k: usize, out: &mut [f64]) {
        for (o, c) in out.iter_mut().zip(series) {
            *o = c[k];
        }
    }
}
