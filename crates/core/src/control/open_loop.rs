//! Open loop: a recorded torque sequence applied with zero-order hold, whatever the arm
//! does (to drive the plant like another simulator or a logged experiment did).
//!
//! Samples `(t_k, tau_k)`, `0 = t_0 < t_1 < ...`: at the control instant `t` the torque is
//! `tau_k` for the last `k` with `t_k <= t` (up to a millionth of a control period of
//! round-off, the rule of the runner's events), and the last sample's after the end. The
//! measurement and the reference are not read (their lengths are checked).

use super::{check_step, ControlError, Controller, Measurement, Reference};

/// The sequence, fixed at construction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OpenLoopConfig {
    /// Sample times, s: `t[0] = 0`, strictly increasing.
    pub t: Vec<f64>,
    /// One torque row per sample, N m (N for a prismatic joint), one entry per joint.
    pub tau: Vec<Vec<f64>>,
}

/// The open-loop "controller".
#[derive(Clone, Debug)]
pub struct OpenLoop {
    n: usize,
    times: Vec<f64>,
    /// Row-major: sample `k`'s torques at `k n .. (k + 1) n`.
    torques: Vec<f64>,
    slack: f64,
    /// The sample applied last (the search starts there; steps go forward in time).
    cursor: usize,
}

fn err(field: String, value: impl std::fmt::Display, expected: impl Into<String>) -> ControlError {
    ControlError::Config {
        field,
        value: value.to_string(),
        expected: expected.into(),
    }
}

impl OpenLoop {
    /// Checks the sequence for `n` joints and a control period `period` (s).
    pub fn new(cfg: &OpenLoopConfig, n: usize, period: f64) -> Result<Self, ControlError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(err("period".into(), period, "a finite number > 0 (s)"));
        }
        if cfg.t.is_empty() {
            return Err(err(
                "t".into(),
                "[] (no samples)",
                "at least one sample time, the first 0",
            ));
        }
        if cfg.t.len() != cfg.tau.len() {
            return Err(err(
                "tau".into(),
                format!("{} rows", cfg.tau.len()),
                format!("one row per sample time ({} in t)", cfg.t.len()),
            ));
        }
        if cfg.t[0] != 0.0 {
            return Err(err(
                "t[0]".into(),
                cfg.t[0],
                "0 (the sequence starts with the run)",
            ));
        }
        for k in 1..cfg.t.len() {
            let (a, b) = (cfg.t[k - 1], cfg.t[k]);
            if !(b.is_finite() && b > a) {
                return Err(err(
                    format!("t[{k}]"),
                    b,
                    format!("a finite time > t[{}] = {a} (strictly increasing)", k - 1),
                ));
            }
        }
        let mut torques = Vec::with_capacity(n * cfg.tau.len());
        for (k, row) in cfg.tau.iter().enumerate() {
            if row.len() != n {
                return Err(err(
                    format!("tau[{k}]"),
                    format!("{} entries", row.len()),
                    format!("{n} entries (one per joint)"),
                ));
            }
            if let Some((i, x)) = row.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(err(format!("tau[{k}][{i}]"), x, "a finite torque"));
            }
            torques.extend_from_slice(row);
        }
        Ok(Self {
            n,
            times: cfg.t.clone(),
            torques,
            slack: 1e-6 * period,
            cursor: 0,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always false: a sequence has at least one sample.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Index of the sample held at time `t`.
    pub fn sample_at(&mut self, t: f64) -> usize {
        let t = t + self.slack;
        if t < self.times[self.cursor] {
            // Back in time (a restarted loop): search from the start.
            self.cursor = 0;
        }
        while self.cursor + 1 < self.times.len() && self.times[self.cursor + 1] <= t {
            self.cursor += 1;
        }
        self.cursor
    }
}

impl Controller for OpenLoop {
    fn name(&self) -> &str {
        "open-loop"
    }
    fn step(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        check_step(self.n, y, r, tau)?;
        let k = self.sample_at(t);
        tau.copy_from_slice(&self.torques[k * self.n..(k + 1) * self.n]);
        Ok(())
    }
    fn reset(&mut self) {
        self.cursor = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> OpenLoopConfig {
        OpenLoopConfig {
            t: vec![0.0, 0.003, 0.0055],
            tau: vec![vec![1.0, -1.0], vec![2.0, -2.0], vec![3.0, -3.0]],
        }
    }

    #[test]
    fn holds_each_sample_until_the_next() {
        let mut c = OpenLoop::new(&cfg(), 2, 1e-3).unwrap();
        let (q, z) = ([0.0; 2], [0.0; 2]);
        let y = Measurement {
            q: &q,
            qd: &z,
            qdd: None,
            tau: None,
        };
        let r = Reference {
            q: &q,
            qd: &z,
            qdd: &z,
        };
        let mut tau = [0.0; 2];
        let mut got = vec![];
        for k in 0..8 {
            // k * 1e-3 may miss 0.003 by round-off at k = 3: the slack takes the sample.
            c.step(k as f64 * 1e-3, &y, &r, &mut tau).unwrap();
            got.push(tau[0]);
        }
        assert_eq!(got, [1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0]);
        assert_eq!(tau[1], -3.0);
        // After a reset the sequence starts again.
        c.reset();
        c.step(0.0, &y, &r, &mut tau).unwrap();
        assert_eq!(tau, [1.0, -1.0]);
    }

    #[test]
    fn bad_sequences_name_the_field() {
        let msg = |c: OpenLoopConfig| OpenLoop::new(&c, 2, 1e-3).unwrap_err().to_string();
        let mut c = cfg();
        c.t[2] = 0.003;
        assert!(msg(c).starts_with("t[2] is 0.003, expected a finite time > t[1]"));
        let mut c = cfg();
        c.t[0] = 0.1;
        assert!(msg(c).starts_with("t[0] is 0.1"));
        let mut c = cfg();
        c.tau[1].push(0.0);
        assert!(msg(c).starts_with("tau[1] is 3 entries, expected 2 entries"));
        let mut c = cfg();
        c.tau[2][1] = f64::NAN;
        assert!(msg(c).starts_with("tau[2][1] is NaN"));
        let mut c = cfg();
        c.tau.pop();
        assert!(msg(c).starts_with("tau is 2 rows"));
        assert!(msg(OpenLoopConfig::default()).starts_with("t is [] (no samples)"));
    }
}
