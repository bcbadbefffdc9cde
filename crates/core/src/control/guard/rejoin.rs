//! After the safe mode the reference the controller sees rejoins the host's from where the
//! arm is: `r' = r + o(t)`, with `o` the cubic Hermite from the offset at the exit
//! (`q - q_r`, `qd - qd_r`) to zero over `duration` (docs/FAULTS.md), so the controller does
//! not resume on the error the reference ran up meanwhile (a jump in torque, and for an
//! adaptive law a tracking error it would adapt on).

use crate::signals::{Measurement, Reference};

pub(super) struct Rejoin {
    duration: f64,
    t0: f64,
    active: bool,
    dq: Vec<f64>,
    dqd: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl Rejoin {
    pub(super) fn new(n: usize, duration: f64) -> Self {
        Self {
            duration,
            t0: 0.0,
            active: false,
            dq: vec![0.0; n],
            dqd: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        }
    }

    pub(super) fn reset(&mut self) {
        self.active = false;
    }

    /// Starts at `t` from the measurement `y` against the host's reference `r`.
    pub(super) fn start(&mut self, t: f64, y: &Measurement, r: &Reference) {
        for j in 0..self.dq.len() {
            self.dq[j] = y.q[j] - r.q[j];
            self.dqd[j] = y.qd[j] - r.qd[j];
        }
        self.t0 = t;
        self.active = true;
    }

    /// The reference to give the controller at `t`: `r` offset while rejoining, else `r`.
    pub(super) fn reference<'a>(&'a mut self, t: f64, r: &Reference<'a>) -> Reference<'a> {
        let big_t = self.duration;
        let s = (t - self.t0) / big_t;
        if !self.active || s >= 1.0 {
            self.active = false;
            return *r;
        }
        // Hermite basis: h00 = 2s^3 - 3s^2 + 1 (position), h10 = s^3 - 2s^2 + s (slope).
        let (h00, h10) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
        );
        let (d00, d10) = (6.0 * s * s - 6.0 * s, 3.0 * s * s - 4.0 * s + 1.0);
        let (dd00, dd10) = (12.0 * s - 6.0, 6.0 * s - 4.0);
        for j in 0..self.q.len() {
            let (a, b) = (self.dq[j], big_t * self.dqd[j]);
            self.q[j] = r.q[j] + a * h00 + b * h10;
            self.qd[j] = r.qd[j] + (a * d00 + b * d10) / big_t;
            self.qdd[j] = r.qdd[j] + (a * dd00 + b * dd10) / (big_t * big_t);
        }
        Reference {
            q: &self.q,
            qd: &self.qd,
            qdd: &self.qdd,
        }
    }
}
