//! Sensors, sampled at the control instants.
//!
//! - Ideal: exact `q`, `qd` (and `qdd` where the scenario grants it, as the thesis assumes).
//! - Realistic: encoder quantisation `q_m = round(q / D) D` with `D = 2 pi / counts_per_rev`,
//!   velocity by filtered differentiation `v_k = a v_{k-1} + (1 - a) (q_m,k - q_m,k-1) / T`
//!   with `a = exp(-2 pi f_c T)`, and additive Gaussian noise of standard deviations
//!   `noise_q`, `noise_qd`, all from a seeded generator. No acceleration.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Which sensor model.
#[derive(Clone, Debug, PartialEq)]
pub enum SensorKind {
    Ideal {
        acceleration: bool,
    },
    Realistic {
        counts_per_rev: f64,
        velocity_cutoff_hz: f64,
        noise_q: f64,
        noise_qd: f64,
    },
}

/// Sensor state and output buffers.
#[derive(Clone, Debug)]
pub struct Sensors {
    pub kind: SensorKind,
    period: f64,
    rng: ChaCha8Rng,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    prev_q: Vec<f64>,
    /// The velocity filter's state (before noise).
    vel: Vec<f64>,
    /// Noise distributions of `q` and `qd` (built once).
    noise: Option<(Normal<f64>, Normal<f64>)>,
    started: bool,
    /// The measured torque is each joint's (a joint torque sensor), not what its drive
    /// reports having applied (the command after the limits; the two differ when a drive
    /// fails, `sim::faults`).
    pub joint_torque: bool,
}

impl Sensors {
    pub fn new(kind: SensorKind, n: usize, period: f64, seed: u64) -> Self {
        let noise = match &kind {
            SensorKind::Realistic {
                noise_q, noise_qd, ..
            } => Some((
                Normal::new(0.0, noise_q.max(0.0)).expect("finite noise"),
                Normal::new(0.0, noise_qd.max(0.0)).expect("finite noise"),
            )),
            SensorKind::Ideal { .. } => None,
        };
        Self {
            kind,
            period,
            rng: ChaCha8Rng::seed_from_u64(seed),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            prev_q: vec![0.0; n],
            vel: vec![0.0; n],
            noise,
            started: false,
            joint_torque: false,
        }
    }
    /// Whether `qdd` is measured.
    pub fn has_acceleration(&self) -> bool {
        matches!(self.kind, SensorKind::Ideal { acceleration: true })
    }
    /// Samples the true state.
    pub fn measure(&mut self, q: &[f64], qd: &[f64], qdd: &[f64]) {
        match self.kind {
            SensorKind::Ideal { .. } => {
                // One pass (three `copy_from_slice` of a few numbers are three `memcpy` calls).
                #[allow(clippy::manual_memcpy)]
                for i in 0..q.len() {
                    self.q[i] = q[i];
                    self.qd[i] = qd[i];
                    self.qdd[i] = qdd[i];
                }
            }
            SensorKind::Realistic {
                counts_per_rev,
                velocity_cutoff_hz,
                noise_q,
                noise_qd,
            } => {
                let step = std::f64::consts::TAU / counts_per_rev;
                let a = (-std::f64::consts::TAU * velocity_cutoff_hz * self.period).exp();
                let (nq, nv) = self
                    .noise
                    .expect("realistic sensors have noise distributions");
                for i in 0..q.len() {
                    let qm = (q[i] / step).round() * step;
                    let v = if self.started {
                        (qm - self.prev_q[i]) / self.period
                    } else {
                        qd[i]
                    };
                    let filtered = if self.started {
                        a * self.vel[i] + (1.0 - a) * v
                    } else {
                        v
                    };
                    self.vel[i] = filtered;
                    self.prev_q[i] = qm;
                    self.q[i] = qm
                        + if noise_q > 0.0 {
                            nq.sample(&mut self.rng)
                        } else {
                            0.0
                        };
                    self.qd[i] = filtered
                        + if noise_qd > 0.0 {
                            nv.sample(&mut self.rng)
                        } else {
                            0.0
                        };
                    self.qdd[i] = 0.0;
                }
                self.started = true;
            }
        }
    }
}
