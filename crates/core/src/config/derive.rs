//! Defaults derived from the arm and the control rate, and the sampled-loop check every
//! builder runs (docs/DEFAULTS.md gives the derivations).
//!
//! **Bandwidth.** Each joint `i` gets a natural frequency `omega_i = min(omega_T, omega_A,i)`:
//! - `omega_T`, what the sampling allows: a critically damped PD loop on `H_ii qdd = u` has a
//!   crossover `omega_c = 2.058 omega_n` and a phase margin of 76.3 degrees; the zero-order
//!   hold delays by `T / 2`, costing `omega_c T / 2`. Keeping the margin at 60 degrees (the
//!   textbook target) allows `omega_c T / 2 <= 16.3 degrees`, so `omega_T = 0.2766 / T`
//!   (277 rad/s at 1 kHz).
//! - `omega_A,i = a_i / v_i`, what the actuator allows: `a_i = (tau_max,i - |g_i(q0)|) /
//!   H_ii(q0)` is the acceleration the joint has left after holding the arm, `v_i` its
//!   velocity limit; a loop of bandwidth `omega` turns a velocity error `v` into a demanded
//!   acceleration `omega v`, so at `omega_A,i` a velocity error as large as the joint's
//!   limit asks exactly the acceleration the actuator has. Absent when the model gives no
//!   effort or velocity limit.
//!
//! **Gains.** PD: `kp_i = H_ii w_i^2`, `kv_i = 2 H_ii w_i` (critical damping on the locked
//! inertia, what a joint moves while the servo holds the others) with `w_i <= omega_i`
//! lowered until the coupled loop is no faster than a decoupled one at `omega_T`
//! ([`mode_limited_bandwidths`]).
//! Computed-torque laws: `lambda_i = omega_i`.
//!
//! **The sampled-loop check.** The loop `H(q0) qdd = -Kp e - Kv ed` held over `T`
//! (zero-order hold, sampled state) is stable iff the spectral radius of its `2n x 2n`
//! closed-loop matrix is below 1 ([`coupled_loop_radius`], the criterion every builder
//! applies to the PD and Slotine-Li loops). Per joint, on an inertia `m`, the characteristic
//! polynomial is `z^2 - (2 - p T^2 / 2 - d T) z + (1 - d T + p T^2 / 2)` with `p = kp / m`,
//! `d = kv / m`; by Jury's test it is stable iff `0 < p`, `p T / 2 < d` and `d T < 2`
//! ([`check_sampled_loop`]: exact for the computed-torque laws, whose loop is decoupled in
//! acceleration, with `m = 1`; on the apparent inertia it names the joint of a failing
//! coupled loop).

use nalgebra::DMatrix;

use super::build::err;
use crate::dynamics::crba::{crba, CrbaWs};
use crate::dynamics::rnea::{gravity_torque, RneaWs};
use crate::model::Model;
use crate::signals::ControlError;

/// The continuous critically damped loop's crossover over its natural frequency,
/// `sqrt(2 + sqrt(5))`.
pub(super) const CROSSOVER_RATIO: f64 = 2.058_171_027_271_492;
/// The phase margin kept after the zero-order hold's delay, rad (60 degrees).
const KEPT_MARGIN: f64 = std::f64::consts::PI / 3.0;

/// `omega_T`, rad/s: the natural frequency a loop sampled every `period` s supports with a
/// 60 degree phase margin (module doc).
pub fn sampling_bandwidth(period: f64) -> f64 {
    // The continuous loop's margin is atan(2 omega_c / omega_n) = 76.3 degrees.
    let budget = (2.0 * CROSSOVER_RATIO).atan() - KEPT_MARGIN;
    2.0 * budget / (CROSSOVER_RATIO * period)
}

/// Per joint, the locked inertia `H_ii(q0)` (what joint `i` accelerates while the others
/// are held, as a servoed arm holds them), the apparent inertia `m_i = 1 / (H(q0)^-1)_ii`
/// (what it accelerates when the others are free: at most `H_ii`, much less on a light
/// wrist coupled to the forearm or near a singular configuration), and `g(q0)`.
#[allow(clippy::type_complexity)]
pub(super) fn inertias_and_gravity(
    model: &Model,
    q0: &[f64],
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), ControlError> {
    let n = model.dof();
    let (h, inv) = mass_matrix_and_inverse(model, q0)?;
    let mut g = vec![0.0; n];
    gravity_torque(model, &mut RneaWs::new(model), q0, &mut g)?;
    let locked = (0..n).map(|i| h[(i, i)]).collect();
    Ok((locked, (0..n).map(|i| 1.0 / inv[(i, i)]).collect(), g))
}

/// `H(q)` and its Cholesky factor.
fn mass_matrix_and_cholesky(
    model: &Model,
    q: &[f64],
) -> Result<(DMatrix<f64>, nalgebra::Cholesky<f64, nalgebra::Dyn>), ControlError> {
    let n = model.dof();
    let mut h = DMatrix::zeros(n, n);
    crba(model, &mut CrbaWs::new(model), q, &mut h)?;
    let chol = h
        .clone()
        .cholesky()
        .ok_or(ControlError::NotPositiveDefinite {
            what: "the mass matrix at q0",
        })?;
    Ok((h, chol))
}

/// `H(q0)` and its inverse.
fn mass_matrix_and_inverse(
    model: &Model,
    q0: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>), ControlError> {
    let (h, chol) = mass_matrix_and_cholesky(model, q0)?;
    Ok((h, chol.inverse()))
}

/// The spectral radius of the coupled sampled loop `H qdd = -Kp e - Kv ed` (diagonal `kp`,
/// `kv`) held over `period` at `q0`: the `2n x 2n` closed-loop matrix
/// `[[I - T^2/2 P, T I - T^2/2 D], [-T P, I - T D]]`, `P = H^-1 Kp`, `D = H^-1 Kv`.
pub fn coupled_loop_radius(
    model: &Model,
    q0: &[f64],
    kp: &[f64],
    kv: &[f64],
    period: f64,
) -> Result<f64, ControlError> {
    let n = model.dof();
    let (_, inv) = mass_matrix_and_inverse(model, q0)?;
    let p = &inv * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(kp));
    let d = &inv * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(kv));
    let t = period;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, 0), (n, n))
        .copy_from(&(&eye - &p * (t * t / 2.0)));
    a.view_mut((0, n), (n, n))
        .copy_from(&(&eye * t - &d * (t * t / 2.0)));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&p * t));
    a.view_mut((n, n), (n, n)).copy_from(&(&eye - &d * t));
    // nalgebra's eigenvalue iterations do not end on a non-finite matrix (issue "Faults
    // and hostile input": gains of 1e308 hung the build): such a loop is unbounded.
    if a.iter().any(|x| !x.is_finite()) {
        return Ok(f64::INFINITY);
    }
    Ok(a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

/// Per joint, `omega_i = min(omega_T, omega_A,i)`, rad/s (module doc; the actuator's
/// authority on the locked inertia `H_ii(q0)`), and the apparent inertia `m_i(q0)`.
pub fn joint_bandwidths(
    model: &Model,
    q0: &[f64],
    period: f64,
) -> Result<(Vec<f64>, Vec<f64>), ControlError> {
    let (h, m, g) = inertias_and_gravity(model, q0)?;
    let wt = sampling_bandwidth(period);
    let w = model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| match (j.limits.effort, j.limits.velocity) {
            (Some(tau), Some(v)) if v > 0.0 && tau > g[i].abs() => {
                wt.min((tau - g[i].abs()) / h[i] / v)
            }
            _ => wt,
        })
        .collect();
    Ok((w, m))
}

/// The PD regulator's default gains `kp_i = H_ii w_i^2`, `kv_i = 2 H_ii w_i`: critically damped
/// on the locked inertia, with `w_i` the joint's bandwidth ([`joint_bandwidths`]) lowered
/// where the coupled loop `H edd + Kv ed + Kp e = 0` would be faster than a decoupled loop
/// at the sampling bandwidth `omega_T` ([`mode_limited_bandwidths`]) at `q0`; where that loop
/// is unstable at a configuration of `path`, the limits are taken over the whole path.
pub fn default_pd_gains(
    model: &Model,
    q0: &[f64],
    path: &[Vec<f64>],
    period: f64,
) -> Result<(Vec<f64>, Vec<f64>), ControlError> {
    let gains = |path: &[Vec<f64>]| -> Result<(Vec<f64>, Vec<f64>), ControlError> {
        let (w, h) = mode_limited_bandwidths(model, q0, path, period)?;
        Ok((
            w.iter().zip(&h).map(|(w, h)| h * w * w).collect(),
            w.iter().zip(&h).map(|(w, h)| 2.0 * h * w).collect(),
        ))
    };
    let at_q0 = gains(&[])?;
    // Only where the path needs it: most arms' loops are as stable along their paths as at
    // q0, and the limits over the path would soften them for nothing.
    for q in path {
        if coupled_loop_radius(model, q, &at_q0.0, &at_q0.1, period)? >= 1.0 {
            return gains(path);
        }
    }
    Ok(at_q0)
}

/// `lambda_max(H^-1 K)` for `K = diag(k)`: the symmetric `L^-1 K L^-T`, `H = L L^T`.
fn largest_rate(chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>, k: &[f64]) -> f64 {
    let n = k.len();
    let linv = chol
        .l()
        .solve_lower_triangular(&DMatrix::identity(n, n))
        .expect("a Cholesky factor is invertible");
    let s =
        &linv * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(k)) * linv.transpose();
    if s.iter().any(|x| !x.is_finite()) {
        return f64::INFINITY;
    }
    ((&s + s.transpose()) * 0.5)
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(0.0, f64::max)
}

/// The largest `lambda_max(H(q)^-1 diag(k))` over `q0` and `path`, for each gain set of `ks`.
pub(super) fn largest_rates<const K: usize>(
    model: &Model,
    q0: &[f64],
    path: &[Vec<f64>],
    ks: [&[f64]; K],
) -> Result<[f64; K], ControlError> {
    let mut out = [0.0f64; K];
    for q in std::iter::once(q0).chain(path.iter().map(|q| q.as_slice())) {
        let (_, chol) = mass_matrix_and_cholesky(model, q)?;
        for (o, k) in out.iter_mut().zip(ks) {
            *o = (*o).max(largest_rate(&chol, k));
        }
    }
    Ok(out)
}

/// The bandwidths of [`default_pd_gains`], rad/s. A decoupled loop at `omega_T` has stiffness
/// `omega_T^2` and damping rate `2 omega_T` per unit inertia; the coupled loop's are the
/// eigenvalues of `H^-1 Kp` and `H^-1 Kv`. First per joint, the diagonal of both
/// (`w_i^2 H_ii (H^-1)_ii <= omega_T^2`, `2 w_i H_ii (H^-1)_ii <= 2 omega_T`: a joint whose
/// torque also swings lighter neighbours, `H_ii (H^-1)_ii > 1`, is slowed by that ratio),
/// then all joints by the one factor that brings the largest eigenvalues within the same
/// limits. The gains are set on `H_ii(q0)`; the ratios and eigenvalues are the largest over
/// `q0` and the configurations of `path` (the loop the arm meets as it moves).
///
/// Returns the bandwidths and the locked inertias `H_ii(q0)` they were derived on.
fn mode_limited_bandwidths(
    model: &Model,
    q0: &[f64],
    path: &[Vec<f64>],
    period: f64,
) -> Result<(Vec<f64>, Vec<f64>), ControlError> {
    let n = model.dof();
    let (h, _) = mass_matrix_and_inverse(model, q0)?;
    let (w, _) = joint_bandwidths(model, q0, period)?;
    let wt = sampling_bandwidth(period);
    let hd: Vec<f64> = (0..n).map(|i| h[(i, i)]).collect();
    let mut ratio = vec![0.0f64; n];
    for q in std::iter::once(q0).chain(path.iter().map(|q| q.as_slice())) {
        let (_, inv) = mass_matrix_and_inverse(model, q)?;
        for i in 0..n {
            ratio[i] = ratio[i].max(hd[i] * inv[(i, i)]);
        }
    }
    let mut w: Vec<f64> = (0..n).map(|i| w[i].min(wt / ratio[i])).collect();
    let stiff: Vec<f64> = (0..n).map(|i| hd[i] * w[i] * w[i]).collect();
    let damp: Vec<f64> = (0..n).map(|i| 2.0 * hd[i] * w[i]).collect();
    let [stiff, damp] = largest_rates(model, q0, path, [&stiff, &damp])?;
    let s = (wt / stiff.sqrt()).min(2.0 * wt / damp).min(1.0);
    w.iter_mut().for_each(|w| *w *= s);
    Ok((w, hd))
}

/// The computed-torque laws' default `lambda_i = omega_i`, rad/s.
pub fn default_lambda(model: &Model, q0: &[f64], period: f64) -> Result<Vec<f64>, ControlError> {
    Ok(joint_bandwidths(model, q0, period)?.0)
}

/// The spectral radius of the sampled loop `qdd = -p e - d ed` held over `period`.
pub fn sampled_loop_radius(p: f64, d: f64, period: f64) -> f64 {
    let t = period;
    let tr = 2.0 - p * t * t / 2.0 - d * t;
    let det = 1.0 - d * t + p * t * t / 2.0;
    let disc = tr * tr - 4.0 * det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        ((tr + s) / 2.0).abs().max(((tr - s) / 2.0).abs())
    } else {
        det.max(0.0).sqrt()
    }
}

/// Checks that each joint's loop `m_i qdd = -kp_i e - kv_i ed` is stable when sampled every
/// `period` s with a zero-order hold (Jury: `kv_i < 2 m_i / T` and `kp_i < 2 kv_i / T`).
/// `m_i` is the inertia the gains act on (`H_ii(q0)`, or 1 for gains in acceleration
/// units). The error names the joint's gain, its limit and a value that works (`working`,
/// the derived default, when it is itself stable; else half the limit).
pub fn check_sampled_loop(
    path: &str,
    (kp_name, kv_name): (&str, &str),
    kp: &[f64],
    kv: &[f64],
    m: &[f64],
    period: f64,
    working: (&[f64], &[f64]),
) -> Result<(), ControlError> {
    let hz = 1.0 / period;
    // The gain `name[i]` at or past `limit`, with a working value below it.
    let refuse = |name: &str, i: usize, value: f64, limit: f64, working: f64, why: String| {
        let ok = if working < limit {
            working
        } else {
            0.5 * limit
        };
        err(
            format!("{path}.{name}[{i}]"),
            value,
            format!(
                "< {limit:.6e}, the limit {why} of a loop sampled at {hz} Hz on joint {} (e.g. \
                 {ok:.6e})",
                i + 1
            ),
        )
    };
    for i in 0..kp.len() {
        // Gains that are not positive are the constructors' to refuse, by name.
        if !(kp[i] > 0.0 && kv[i] > 0.0 && m[i] > 0.0) {
            continue;
        }
        let kv_max = 2.0 * m[i] / period;
        if kv[i] >= kv_max {
            let why = format!("2 m / T (m = {:.6e})", m[i]);
            return Err(refuse(kv_name, i, kv[i], kv_max, working.1[i], why));
        }
        let kp_max = 2.0 * kv[i] / period;
        if kp[i] >= kp_max {
            let why = format!("2 {kv_name} / T");
            return Err(refuse(kp_name, i, kp[i], kp_max, working.0[i], why));
        }
    }
    Ok(())
}

/// The apparent inertia `m_i = 1 / (H(q0)^-1)_ii` of each joint of `model`.
pub fn apparent_inertia(model: &Model, q0: &[f64]) -> Result<Vec<f64>, ControlError> {
    Ok(inertias_and_gravity(model, q0)?.1)
}

/// The tip body's size `r_b`, m: the largest of the tip frame's offset in its body and the
/// body's centre of mass (where a payload sits and what its first and second moments scale
/// with). At least 1 cm.
pub fn tip_body_size(model: &Model) -> f64 {
    let tip = &model.frames()[model.tip_frame()];
    let c = if tip.body < model.dof() {
        model.inertia(tip.body).com().norm()
    } else {
        0.0
    };
    tip.placement.trans.norm().max(c).max(1e-2)
}

/// `|g|` of the model, m/s^2 (standard gravity when the model has none: the scales below
/// still need one).
pub(super) fn gravity_or_standard(model: &Model) -> f64 {
    match model.gravity().norm() {
        x if x > 0.0 => x,
        _ => 9.80665,
    }
}

/// `(sigma_j / tau_s)^2` by unit, rad^2/(N m)^2 per unit^2. A full-scale payload of mass
/// `m_s` on the tip body (size `r_b`, [`tip_body_size`]) at the reach `R` makes the
/// full-scale torque `tau_s = m_s g R`; its parameters' full scales are `sigma = m_s`,
/// `m_s r_b`, `m_s r_b^2`, and friction `m_s g r_b` (the payload's torque about its own
/// joint). So `kg: 1 / (g R)^2`, `kg m: (r_b / (g R))^2`, `kg m^2: (r_b^2 / (g R))^2`,
/// friction `(r_b / R)^2`: independent of `m_s` (standard gravity when the model has none).
pub fn full_scale_ratio(model: &Model) -> super::GainByUnit {
    let g = gravity_or_standard(model);
    let big_r = model.reach();
    let rb = tip_body_size(model);
    let kg = 1.0 / (g * big_r).powi(2);
    super::GainByUnit {
        kg,
        kg_m: kg * rb * rb,
        kg_m2: kg * rb.powi(4),
        friction: Some((rb / big_r).powi(2)),
    }
}

fn scaled(p: super::GainByUnit, s: f64) -> super::GainByUnit {
    super::GainByUnit {
        kg: s * p.kg,
        kg_m: s * p.kg_m,
        kg_m2: s * p.kg_m2,
        friction: p.friction.map(|f| s * f),
    }
}

/// The least-squares gain `P(0)` by unit: a prior worth one control period of data. The
/// estimators accumulate the information `int W^T W dt` of rows filtered by
/// `1 / (s + lambda_f)`, whose magnitude is `|Y| / lambda_f`; a full-scale parameter's row
/// is `|Y_j| ~ tau_s / sigma_j` ([`full_scale_ratio`]), so one period `T` carries
/// `T (tau_s / (sigma_j lambda_f))^2`, and `P_jj(0) = lambda_f^2 (sigma_j / tau_s)^2 / T`
/// (`lambda_f = 2 pi filter_hz`).
pub fn default_ls_gain(model: &Model, filter_hz: f64, period: f64) -> super::GainByUnit {
    let lf = 2.0 * std::f64::consts::PI * filter_hz;
    scaled(full_scale_ratio(model), lf * lf / period)
}

/// The gradient adaptation gain by unit: `Gamma = omega_a K_D (sigma / tau_s)^2` with
/// [`full_scale_ratio`], `K_D` the mean of the servo's damping `2 lambda_i H_ii(q0)` and
/// `omega_a = min lambda_i / 10` (adaptation a decade slower than the servo). Linearised,
/// Slotine-Li's `s ~ Y theta~ / K_D` turns `theta~' = -Gamma Y^T s` into a rate
/// `Gamma |Y_j|^2 / K_D`; with `|Y_j| ~ tau_s / sigma_j` that rate is `omega_a`.
pub fn default_gradient_gain(
    model: &Model,
    lambda: &[f64],
    q0: &[f64],
) -> Result<super::GainByUnit, ControlError> {
    let h = apparent_inertia(model, q0)?;
    let n = lambda.len().max(1) as f64;
    let kd = lambda.iter().zip(&h).map(|(l, h)| 2.0 * l * h).sum::<f64>() / n;
    let wa = lambda.iter().cloned().fold(f64::INFINITY, f64::min) / 10.0;
    Ok(scaled(full_scale_ratio(model), wa * kd))
}

/// The gradient gain of the adaptive computed-torque laws (the thesis's and Craig-Hsu-Sastry)
/// by unit: the rate of [`default_gradient_gain`] through their own error signal
/// `sigma = c_e e + c_ed ed`. Their update `theta~' = -Gamma K^T H^-1 sigma` sees, for a slow
/// `theta~`, the servo error `e ~ H^-1 K theta~ / lambda^2` (Eq. 4.25 at rest), so its rate is
/// `Gamma |K_j|^2 c_e / (lambda^2 m^2)`: the Slotine-Li rate `Gamma |Y_j|^2 / K_D` with
/// `K_D` replaced by `G_i = lambda_i^2 m_i^2 / c_e,i` (`m_i` the apparent inertia; for
/// Craig-Hsu-Sastry's `c_e = lambda / 2`, `G = K_D m`; for the thesis's `c_e = 4 lambda^3 p_b`,
/// `G = m^2 / (4 lambda p_b)`). The rate goes as `1 / m_i^2`, so the lightest joint sets it:
/// `Gamma = omega_a min_i(G_i) (sigma / tau_s)^2`, no joint adapting faster than `omega_a`.
pub fn default_act_gradient_gain(
    model: &Model,
    lambda: &[f64],
    ce: &[f64],
    q0: &[f64],
) -> Result<super::GainByUnit, ControlError> {
    let m = apparent_inertia(model, q0)?;
    let g = (0..lambda.len())
        .map(|i| (lambda[i] * m[i]).powi(2) / ce[i])
        .fold(f64::INFINITY, f64::min);
    let wa = lambda.iter().cloned().fold(f64::INFINITY, f64::min) / 10.0;
    Ok(scaled(full_scale_ratio(model), wa * g))
}

/// Checks the coupled sampled loop `H(q0) qdd = -Kp e - Kv ed` at `period`
/// ([`coupled_loop_radius`] < 1), the exact criterion for the loop linearised at `q0`.
/// When it fails, the error names the first joint whose own loop on its apparent inertia
/// fails Jury's test ([`check_sampled_loop`]), else the coupled loop as a whole; with a
/// value that works (`working`, the derived gains).
#[allow(clippy::too_many_arguments)]
pub fn check_coupled_loop(
    path: &str,
    names: (&str, &str),
    model: &Model,
    q0: &[f64],
    kp: &[f64],
    kv: &[f64],
    period: f64,
    working: (&[f64], &[f64]),
) -> Result<(), ControlError> {
    let r = coupled_loop_radius(model, q0, kp, kv, period)?;
    if r < 1.0 {
        return Ok(());
    }
    let m = apparent_inertia(model, q0)?;
    check_sampled_loop(path, names, kp, kv, &m, period, working)?;
    Err(err(
        path,
        format!(
            "{}, {} whose coupled sampled loop has spectral radius {r:.6} at q0",
            names.0, names.1
        ),
        format!(
            "a loop stable at {} Hz (radius < 1; the derived gains give {:.6})",
            1.0 / period,
            coupled_loop_radius(model, q0, working.0, working.1, period)?
        ),
    ))
}
