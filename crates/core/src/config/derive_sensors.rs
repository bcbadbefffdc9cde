//! Realistic sensors' defaults fitted to the arm and the control rate (docs/DEFAULTS.md).
//!
//! **Velocity filter.** The first-order filter on the differenced encoder delays as much as
//! the zero-order hold does at the crossover of a loop at the sampling bandwidth
//! (`omega_c = 2.058 omega_T`, [`super::sampling_bandwidth`]): `atan(omega_c / omega_f) =
//! omega_c T / 2`, so `omega_f = omega_c / tan(omega_c T / 2)` (310 Hz at 1 kHz). Slower
//! filters eat the phase margin the derived gains keep; faster ones pass the quantisation
//! noise below.
//!
//! **Encoder.** With quantum `D = 2 pi / counts_per_rev` the quantisation error is uniform
//! (variance `D^2 / 12`) and independent between samples; differenced over `T` and filtered
//! (`a = exp(-omega_f T)`) it gives the velocity noise `sigma_v = D (1 - a) / (T sqrt(6 (1 +
//! a)))` (the filter's impulse response differenced, summed in squares). Through the PD
//! regulator's damping (the derived `kv_i`, [`super::default_pd_gains`]) that is a torque
//! noise `kv_i sigma_v`; the encoder is fine enough when it stays within the precision asked
//! of the payload, `PRECISION m_s g l_i` on every joint ([`super::payload_scale`], `l_i` the
//! lever from the joint to the tip, at least the tip body's size). `counts_per_rev` is the
//! smallest power of two that meets it on every joint (encoders count in binary).

use super::derive::{gravity_or_standard, sampling_bandwidth, tip_body_size, CROSSOVER_RATIO};
use super::derive_payload::{levers, payload_scale, PRECISION};
use crate::model::Model;
use crate::signals::ControlError;

/// The velocity filter's default cut-off, Hz (module doc).
pub fn default_velocity_cutoff_hz(period: f64) -> f64 {
    let wc = CROSSOVER_RATIO * sampling_bandwidth(period);
    wc / (wc * period / 2.0).tan() / std::f64::consts::TAU
}

/// The velocity noise of encoder quantum `step` (rad) differenced every `period` s and
/// filtered at `cutoff_hz`, rad/s (module doc).
pub fn quantisation_velocity_noise(step: f64, period: f64, cutoff_hz: f64) -> f64 {
    let a = (-std::f64::consts::TAU * cutoff_hz * period).exp();
    step * (1.0 - a) / (period * (6.0 * (1.0 + a)).sqrt())
}

/// The encoder's default counts per revolution for `model` at `q0`, with the velocity filter
/// at `cutoff_hz` (module doc).
pub fn default_counts_per_rev(
    model: &Model,
    q0: &[f64],
    period: f64,
    cutoff_hz: f64,
) -> Result<f64, ControlError> {
    // The gains at q0 alone (the path can only lower them: a finer encoder).
    let (_, kv) = super::default_pd_gains(model, q0, &[], period)?;
    let m_s = payload_scale(model, q0)?;
    let g = gravity_or_standard(model);
    let rb = tip_body_size(model);
    let unit_noise = quantisation_velocity_noise(1.0, period, cutoff_hz);
    let step = levers(model)
        .iter()
        .zip(&kv)
        .map(|(l, kv)| PRECISION * m_s * g * l.max(rb) / (kv * unit_noise))
        .fold(f64::INFINITY, f64::min);
    let counts = std::f64::consts::TAU / step;
    Ok(2f64.powi(counts.log2().ceil().max(0.0) as i32))
}
