//! A default exciting trajectory for any arm: Eq. 4.80 generalised to `n` joints and kept
//! inside the joint limits (docs/DEFAULTS.md).
//!
//! `q_i = A_i + B_i [sin(k1_i w t + phi_i) + sin(k2_i w t + phi_i)]`, so `|q_i - A_i| <= 2 B_i`,
//! `|qd_i| <= B_i w (k1_i + k2_i)`, `|qdd_i| <= B_i w^2 (k1_i^2 + k2_i^2)`.
//! - the multipliers cycle through the thesis's `(10, 8), (6, 4), (2, 1)` (joint 1 fastest);
//! - `w`: the highest harmonic `10 w` at half the slowest servo bandwidth
//!   (`min omega_i / 2`, [`super::joint_bandwidths`]), so every harmonic is tracked with a
//!   phase lag below 27 degrees by a critically damped loop;
//! - `A_i`: the centre of the joint's range (`q0_i` where the joint is unlimited);
//! - `B_i`: the largest amplitude using at most half of each limit: half the half-range in
//!   position, half the velocity limit, half the acceleration the actuator has left after
//!   gravity at `A` (`(tau_max - |g(A)|) / H_ii(A)`), with the authority below where the
//!   model gives no effort or velocity limit;
//! - `phi_i = pi i / n`, so no two joints move in phase.
//!
//! A joint whose model gives no effort or no velocity limit (a DH table, a URDF without
//! `<limit>`) is given the authority of an actuator sized for the arm's weight: one that
//! accelerates the tip of its lever `l_i` (the chain from the joint to the tip frame, at least
//! the tip body's size) at `g` and moves it at `sqrt(g l_i)`, the speed of a pendulum of that
//! length swinging through one radian: `a_i = g / l_i`, `v_i = sqrt(g / l_i)` (prismatic:
//! `g`, `sqrt(g l_i)`). Its bandwidth is then at most `a_i / v_i = sqrt(g / l_i)`, as
//! `omega_A,i` is for a joint with both limits ([`super::joint_bandwidths`]).

use super::derive::{gravity_or_standard, inertias_and_gravity, joint_bandwidths, tip_body_size};
use super::derive_payload::levers;
use crate::model::Model;
use crate::signals::ControlError;
use crate::sim::trajectory::THESIS_MULTIPLIERS;

/// Fraction of each limit the reference may use.
const LIMIT_SHARE: f64 = 0.5;

/// The parameters of the default exciting trajectory: `(A, B, phi, omega, multipliers)`.
pub struct ExcitingHarmonic {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub phi: Vec<f64>,
    pub omega: f64,
    pub multipliers: Vec<[f64; 2]>,
}

/// The default exciting trajectory of `model` (module doc), `q0` the configuration used for
/// unlimited joints, `period` the control period (it bounds the servo bandwidth).
pub fn exciting_harmonic(
    model: &Model,
    q0: &[f64],
    period: f64,
) -> Result<ExcitingHarmonic, ControlError> {
    let n = model.dof();
    let multipliers: Vec<[f64; 2]> = (0..n).map(|i| THESIS_MULTIPLIERS[i % 3]).collect();
    let joints = model.joints();
    let a: Vec<f64> = joints
        .iter()
        .enumerate()
        .map(|(i, j)| match (j.limits.lower, j.limits.upper) {
            (Some(lo), Some(hi)) => 0.5 * (lo + hi),
            _ => q0[i],
        })
        .collect();
    let (w, _) = joint_bandwidths(model, &a, period)?;
    let assumed = assumed_authority(model);
    let omega = w
        .iter()
        .zip(joints)
        .zip(&assumed)
        .map(
            |((w, j), (acc, v))| match (j.limits.effort, j.limits.velocity) {
                (Some(_), Some(_)) => *w,
                _ => w.min(acc / v),
            },
        )
        .fold(f64::INFINITY, f64::min)
        / 2.0
        / 10.0;
    let (h, _, g) = inertias_and_gravity(model, &a)?;
    let b = joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let [k1, k2] = multipliers[i];
            let mut b = f64::INFINITY;
            if let (Some(lo), Some(hi)) = (j.limits.lower, j.limits.upper) {
                b = b.min(LIMIT_SHARE * 0.5 * (hi - lo) / 2.0);
            }
            let v = j.limits.velocity.unwrap_or(assumed[i].1);
            b = b.min(LIMIT_SHARE * v / (omega * (k1 + k2)));
            let spare = match j.limits.effort {
                Some(tau) => (tau - g[i].abs()).max(0.0) / h[i],
                None => assumed[i].0,
            };
            b.min(LIMIT_SHARE * spare / (omega * omega * (k1 * k1 + k2 * k2)))
        })
        .collect();
    let phi = (0..n)
        .map(|i| std::f64::consts::PI * i as f64 / n as f64)
        .collect();
    Ok(ExcitingHarmonic {
        a,
        b,
        phi,
        omega,
        multipliers,
    })
}

/// Per joint, the acceleration and speed an actuator sized for the arm's weight gives
/// (module doc): `(g / l_i, sqrt(g / l_i))`, prismatic `(g, sqrt(g l_i))`.
fn assumed_authority(model: &Model) -> Vec<(f64, f64)> {
    let g = gravity_or_standard(model);
    let rb = tip_body_size(model);
    levers(model)
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let l = l.max(rb);
            if model.prismatic[i] {
                (g, (g * l).sqrt())
            } else {
                (g / l, (g / l).sqrt())
            }
        })
        .collect()
}
