//! Disturbances added to the plant's joint torques.
//!
//! The thesis's random torque "opposing the joint motions" (Sections 4.6, 5.7): per joint
//! `d_i(t) = -A_i u_i(t) sign(qd_i(t_k))`, with `u_i` uniform in `[0, 1]`, redrawn every
//! `1 / (2 bandwidth)` s (a zero-order-held random sequence whose spectrum extends to about
//! `bandwidth` Hz), held over each control period like the torque. `A_i` is the amplitude in
//! N m: the scenario gives it as a percentage of the *typical maximum control signal*, defined
//! per joint as the peak `|tau_i|` of the nominal run (computed torque with the exact model,
//! no disturbance, no events, ideal sensors, the same trajectory and horizon). Torque pulses
//! add `torque` on one joint over `[t, t + duration)`.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A rectangular torque pulse on one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Pulse {
    pub t: f64,
    pub duration: f64,
    pub joint: usize,
    pub torque: f64,
}

/// Random opposing torque and pulses.
#[derive(Clone, Debug)]
pub struct Disturbance {
    /// Amplitude `A_i`, N m.
    pub amplitude: Vec<f64>,
    /// Hold time of the random sequence, s (`1 / (2 bandwidth)`).
    pub hold: f64,
    pub pulses: Vec<Pulse>,
    rng: ChaCha8Rng,
    u: Vec<f64>,
    next_draw: f64,
}

impl Disturbance {
    pub fn new(amplitude: Vec<f64>, bandwidth_hz: f64, pulses: Vec<Pulse>, seed: u64) -> Self {
        let n = amplitude.len();
        Self {
            amplitude,
            hold: 0.5 / bandwidth_hz,
            pulses,
            rng: ChaCha8Rng::seed_from_u64(seed),
            u: vec![0.0; n],
            next_draw: 0.0,
        }
    }
    /// No disturbance on `n` joints.
    pub fn none(n: usize) -> Self {
        Self::new(vec![0.0; n], 1.0, vec![], 0)
    }
    /// The disturbance torque at control instant `t` for true joint velocities `qd`.
    pub fn sample(&mut self, t: f64, qd: &[f64], out: &mut [f64]) {
        if t >= self.next_draw {
            for u in self.u.iter_mut() {
                *u = self.rng.random_range(0.0..1.0);
            }
            while self.next_draw <= t {
                self.next_draw += self.hold;
            }
        }
        for i in 0..out.len() {
            let s = if qd[i] > 0.0 {
                1.0
            } else if qd[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            out[i] = -self.amplitude[i] * self.u[i] * s;
        }
        for p in &self.pulses {
            if t >= p.t && t < p.t + p.duration {
                out[p.joint] += p.torque;
            }
        }
    }
}
