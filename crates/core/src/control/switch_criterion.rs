//! When is it safe to hand the arm back from the PD regulator to the adaptive law?
//!
//! Notation: `e = q_d - q`, `theta_tilde` the parameter mismatch the adaptive law will start
//! with (estimated by the supervisor from how much the estimate still moves), `D` the bound
//! on the disturbance torque per joint (a design assumption), `H_hat` the inertia matrix of
//! the estimated model at the current configuration and `K` the torque regressor of the
//! estimated parameters at the current state.
//!
//! - [`SwitchCriterion::Thesis`]: Eq. 5.34 as written,
//!   `Vdot = alpha^T gamma alpha + beta^T gamma beta + v^T gamma v + 2 f^T gamma v` with
//!   `alpha = A x`, `beta = B H_hat^-1 K theta_tilde`, `v = B H_hat^-1 D_tilde`
//!   (`D_tilde = D sign(qd)`, the disturbance opposing the motion), `f = alpha + beta + v`,
//!   `gamma = A^T P + P A`, `P = diag(P_A, P_B)`, `A = [[0, I], [-Lambda^2, -2 Lambda]]`; it
//!   holds when `Vdot <= vdot_max`. Per joint `gamma_i = [[0, c_i], [c_i, -4 lambda_i p_Bi]]`
//!   with `c_i = p_Ai - lambda_i^2 p_Bi`: indefinite unless `p_A = lambda^2 p_B`, so the sign
//!   of `alpha^T gamma alpha` says nothing about stability (see docs/SUPERVISOR.md).
//! - [`SwitchCriterion::UltimateBound`]: a bound on the servo error after the switch, from
//!   the error dynamics of the law that will run ([`LawStructure`]), with the estimate held
//!   at the hand-over value so that the mismatch acts as a bounded torque added to `D`: per
//!   joint `d_i = D_i + c sigma sqrt((K Gamma K^T)_ii)`, the mismatch torque at `c` standard
//!   deviations of the estimate (`sigma^2 Gamma` approximating its covariance, `sigma` the
//!   estimator's prediction-error RMS);
//!   it holds when every joint's bound is within `servo_tolerance`. For the Slotine-Li family,
//!   `H sdot + C s + K_D s = d`, and `V_s = 1/2 s^T H s` has
//!   `Vdot_s = -s^T K_D s + s^T d <= -|s|_KD^2 + |s|_KD |d|_KD^-1` (`Hdot - 2C` skew), so
//!   `V_s` decreases outside `s^T K_D s <= d^T K_D^-1 d` and
//!   `V_s(t) <= V* = max(V_s(0), 1/2 mu d^T K_D^-1 d)` with
//!   `mu >= lambda_max(K_D^-1/2 H K_D^-1/2)` (Gershgorin), hence
//!   `|s_i(t)| <= S_i = sqrt(2 V* (H^-1)_ii)` and, since `edot_i = -lambda_i e_i + s_i`,
//!   `|e_i(t)| <= max(|e_i(0)|, S_i / lambda_i)`. For the computed-torque family each joint is a
//!   critically damped second-order system driven by `w = H_hat^-1 d`, whose impulse
//!   response `t exp(-lambda t)` has L1 norm `1 / lambda^2`:
//!   `|e_i(t)| <= |e_i(0)| + |edot_i(0) + lambda_i e_i(0)| / (e lambda_i) + |w_i|_max / lambda_i^2`.
//!   Adaptation (when the bound on `D` holds, `V` of the law does not increase) moves the
//!   estimate towards the truth; the held-estimate bound is the one the supervisor can
//!   evaluate before the switch. `K` is taken at the current state.
//!
//! Evaluation allocates nothing (workspace [`CriterionWs`]).

use nalgebra::DMatrix;

use super::LawStructure;
use crate::linalg::cholesky_solve_in_place;

/// The switch-back robustness test.
#[derive(Clone, Debug, PartialEq)]
pub enum SwitchCriterion {
    /// No robustness test (convergence of the estimator alone decides).
    None,
    /// Eq. 5.34 as written (see the module doc).
    Thesis {
        lambda: Vec<f64>,
        p_a: Vec<f64>,
        p_b: Vec<f64>,
        /// The "reasonable negative value" of `Vdot` below which the switch is allowed.
        vdot_max: f64,
    },
    /// The ultimate bound of the servo error of the law that will run (see the module doc):
    /// what the mismatch and the disturbance leave once the present error has decayed.
    UltimateBound {
        /// Largest predicted servo error allowed, rad (or m for prismatic joints).
        servo_tolerance: f64,
        /// The mismatch torque is taken at this many standard deviations of the estimate.
        confidence: f64,
    },
    /// The same bound on the peak: the ultimate bound or the transient from the present
    /// error, whichever is larger (see the module doc).
    PeakBound {
        servo_tolerance: f64,
        confidence: f64,
    },
}

impl SwitchCriterion {
    /// The standard deviations of the estimate the bound takes (`None` for the criteria
    /// that do not use the estimate's covariance).
    pub fn confidence(&self) -> Option<f64> {
        match self {
            Self::UltimateBound { confidence, .. } | Self::PeakBound { confidence, .. } => {
                Some(*confidence)
            }
            Self::None | Self::Thesis { .. } => None,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Thesis { .. } => "thesis-5.34",
            Self::UltimateBound { .. } => "ultimate-bound",
            Self::PeakBound { .. } => "peak-bound",
        }
    }
}

/// The state the criterion is evaluated at.
pub struct CriterionInput<'a> {
    pub e: &'a [f64],
    pub ed: &'a [f64],
    pub qd: &'a [f64],
    /// `H_hat` and its Cholesky factor.
    pub h_hat: &'a DMatrix<f64>,
    pub chol: &'a DMatrix<f64>,
    /// Torque regressor of the estimated parameters, `n x p`.
    pub k: &'a DMatrix<f64>,
    /// Estimated mismatch `theta_tilde` (signed), `p` entries: the estimate's recent
    /// movement (the thesis criterion's `P~`).
    pub mismatch: &'a [f64],
    /// The estimator's gain `Gamma`, prediction-error RMS `sigma` and covariance time
    /// `tau_c`: `sigma^2 tau_c Gamma` approximates the covariance of the estimate (the
    /// ultimate bound's mismatch; [`crate::estimation::Estimator::covariance_time`]).
    pub gain: &'a DMatrix<f64>,
    pub sigma: f64,
    pub covariance_time: f64,
    /// Disturbance bound per joint, N m.
    pub disturbance: &'a [f64],
}

/// Preallocated scratch of [`evaluate`].
#[derive(Clone, Debug)]
pub struct CriterionWs {
    hinv: DMatrix<f64>,
    col: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl CriterionWs {
    pub fn new(n: usize) -> Self {
        Self {
            hinv: DMatrix::zeros(n, n),
            col: vec![0.0; n],
            a: vec![0.0; n],
            b: vec![0.0; n],
        }
    }
}

/// The criterion's value and whether it allows the switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CriterionValue {
    /// `Vdot` (thesis) or the largest predicted servo error (ultimate bound).
    pub value: f64,
    pub limit: f64,
    pub holds: bool,
}

fn inverse(chol: &DMatrix<f64>, ws: &mut CriterionWs) {
    let n = chol.nrows();
    for j in 0..n {
        ws.col.fill(0.0);
        ws.col[j] = 1.0;
        cholesky_solve_in_place(chol, &mut ws.col);
        for i in 0..n {
            ws.hinv[(i, j)] = ws.col[i];
        }
    }
}

/// `out = H_hat^-1 v`.
fn hinv_times(hinv: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let n = v.len();
    for i in 0..n {
        let mut s = 0.0;
        for j in 0..n {
            s += hinv[(i, j)] * v[j];
        }
        out[i] = s;
    }
}

/// Evaluates `criterion` for the law `law` at `x`.
pub fn evaluate(
    criterion: &SwitchCriterion,
    law: LawStructure,
    x: &CriterionInput,
    ws: &mut CriterionWs,
) -> CriterionValue {
    let n = x.e.len();
    let p = x.mismatch.len();
    match criterion {
        SwitchCriterion::None => CriterionValue {
            value: 0.0,
            limit: 0.0,
            holds: true,
        },
        SwitchCriterion::Thesis {
            lambda,
            p_a,
            p_b,
            vdot_max,
        } => {
            inverse(x.chol, ws);
            // w_beta = H^-1 K theta_tilde into ws.b; w_v = H^-1 D_tilde into ws.col.
            for i in 0..n {
                let mut s = 0.0;
                for k in 0..p {
                    s += x.k[(i, k)] * x.mismatch[k];
                }
                ws.a[i] = s;
            }
            hinv_times(&ws.hinv, &ws.a, &mut ws.b);
            for i in 0..n {
                ws.a[i] = x.disturbance[i] * crate::estimation::sign(x.qd[i]);
            }
            hinv_times(&ws.hinv, &ws.a, &mut ws.col);
            let mut vdot = 0.0;
            for i in 0..n {
                let l = lambda[i];
                let (kp, kv) = (l * l, 2.0 * l);
                let c = p_a[i] - kp * p_b[i];
                let d = -2.0 * kv * p_b[i];
                // (x1, x2)^T gamma_i (y1, y2)
                let form =
                    |x: (f64, f64), y: (f64, f64)| c * (x.0 * y.1 + x.1 * y.0) + d * x.1 * y.1;
                let al = (x.ed[i], -kp * x.e[i] - kv * x.ed[i]);
                let be = (0.0, ws.b[i]);
                let v = (0.0, ws.col[i]);
                let f = (al.0 + be.0 + v.0, al.1 + be.1 + v.1);
                vdot += form(al, al) + form(be, be) + form(v, v) + 2.0 * form(f, v);
            }
            CriterionValue {
                value: vdot,
                limit: *vdot_max,
                holds: vdot <= *vdot_max,
            }
        }
        SwitchCriterion::UltimateBound {
            servo_tolerance,
            confidence,
        }
        | SwitchCriterion::PeakBound {
            servo_tolerance,
            confidence,
        } => {
            let peak = matches!(criterion, SwitchCriterion::PeakBound { .. });
            inverse(x.chol, ws);
            // d_i = D_i + c sigma sqrt(tau_c (K Gamma K^T)_ii): the disturbance bound plus the
            // mismatch torque at c standard deviations of the estimate.
            // Gamma is symmetric: (K Gamma K^T)_ii = sum_k K_ik (Gamma_kk K_ik + 2 sum_{l>k}
            // Gamma_kl K_il), over columns of Gamma (contiguous).
            let g = x.gain.as_slice();
            for i in 0..n {
                let mut q = 0.0;
                for k in 0..p {
                    let kik = x.k[(i, k)];
                    if kik == 0.0 {
                        continue;
                    }
                    let col = &g[k * p..(k + 1) * p];
                    let mut off = 0.0;
                    for l in k + 1..p {
                        off += col[l] * x.k[(i, l)];
                    }
                    q += kik * (col[k] * kik + 2.0 * off);
                }
                ws.b[i] = x.disturbance[i]
                    + confidence * x.sigma * (x.covariance_time * q.max(0.0)).sqrt();
            }
            let bound = match law {
                LawStructure::Sliding { lambda, kd, .. } => {
                    // s = edot + Lambda e (its sign does not matter here).
                    let mut shs = 0.0;
                    for i in 0..n {
                        ws.a[i] = x.ed[i] + lambda[i] * x.e[i];
                    }
                    for i in 0..n {
                        for j in 0..n {
                            shs += ws.a[i] * x.h_hat[(i, j)] * ws.a[j];
                        }
                    }
                    // K_D-weighted: s^T d <= |s|_KD |d|_KD^-1, so V_s decreases outside
                    // s^T K_D s <= d^T K_D^-1 d, where 1/2 s^T H s <= 1/2 mu d^T K_D^-1 d with
                    // mu >= lambda_max(K_D^-1/2 H K_D^-1/2) (Gershgorin).
                    let dkd: f64 = (0..n).map(|i| ws.b[i] * ws.b[i] / kd[i]).sum();
                    let mu = (0..n)
                        .map(|i| {
                            (0..n)
                                .map(|j| x.h_hat[(i, j)].abs() / (kd[i] * kd[j]).sqrt())
                                .sum::<f64>()
                        })
                        .fold(0.0, f64::max);
                    let ultimate = 0.5 * mu * dkd;
                    let vstar = if peak {
                        (0.5 * shs).max(ultimate)
                    } else {
                        ultimate
                    };
                    (0..n)
                        .map(|i| {
                            let e_i = (2.0 * vstar * ws.hinv[(i, i)]).sqrt() / lambda[i];
                            if peak {
                                x.e[i].abs().max(e_i)
                            } else {
                                e_i
                            }
                        })
                        .fold(0.0, f64::max)
                }
                LawStructure::ComputedTorque { lambda, .. } => {
                    ws.a.copy_from_slice(&ws.b);
                    (0..n)
                        .map(|i| {
                            let w: f64 = (0..n).map(|j| ws.hinv[(i, j)].abs() * ws.a[j]).sum();
                            let l = lambda[i];
                            let transient = if peak {
                                x.e[i].abs()
                                    + (x.ed[i] + l * x.e[i]).abs() / (std::f64::consts::E * l)
                            } else {
                                0.0
                            };
                            transient + w / (l * l)
                        })
                        .fold(0.0, f64::max)
                }
            };
            CriterionValue {
                value: bound,
                limit: *servo_tolerance,
                holds: bound <= *servo_tolerance,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A large present servo error with the estimate exact and no disturbance: the ultimate
    /// bound is zero (the error decays under the law), the peak bound is at least the error.
    #[test]
    fn the_ultimate_bound_leaves_out_the_present_error_and_the_peak_bound_keeps_it() {
        let n = 2;
        let h = DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 0.5]);
        let chol = h.clone().cholesky().unwrap().l();
        let k = DMatrix::from_row_slice(2, 1, &[1.0, 0.5]);
        let gain = DMatrix::from_element(1, 1, 0.1);
        let (lambda, kd, gamma) = ([10.0, 10.0], [40.0, 10.0], [0.1]);
        let x = CriterionInput {
            e: &[0.3, -0.2],
            ed: &[0.5, 0.1],
            qd: &[0.1, 0.1],
            h_hat: &h,
            chol: &chol,
            k: &k,
            mismatch: &[0.0],
            gain: &gain,
            sigma: 0.0,
            covariance_time: 0.064,
            disturbance: &[0.0, 0.0],
        };
        let mut ws = CriterionWs::new(n);
        for law in [
            LawStructure::Sliding {
                lambda: &lambda,
                kd: &kd,
                gamma: &gamma,
            },
            LawStructure::ComputedTorque {
                lambda: &lambda,
                gamma: &gamma,
            },
        ] {
            let c = |criterion| evaluate(&criterion, law, &x, &mut CriterionWs::new(n));
            let ultimate = c(SwitchCriterion::UltimateBound {
                servo_tolerance: 0.05,
                confidence: 2.0,
            });
            let peak = c(SwitchCriterion::PeakBound {
                servo_tolerance: 0.05,
                confidence: 2.0,
            });
            assert_eq!(ultimate.value, 0.0);
            assert!(ultimate.holds);
            assert!(peak.value >= 0.3 && !peak.holds, "{peak:?}");
        }
        // With a disturbance the ultimate bound grows with it (sliding: as d / (lambda K_D)).
        let d1 = [1.0, 1.0];
        let d2 = [2.0, 2.0];
        let law = LawStructure::Sliding {
            lambda: &lambda,
            kd: &kd,
            gamma: &gamma,
        };
        let crit = SwitchCriterion::UltimateBound {
            servo_tolerance: 0.05,
            confidence: 2.0,
        };
        let v1 = evaluate(
            &crit,
            law,
            &CriterionInput {
                disturbance: &d1,
                ..x
            },
            &mut ws,
        )
        .value;
        let v2 = evaluate(
            &crit,
            law,
            &CriterionInput {
                disturbance: &d2,
                ..x
            },
            &mut ws,
        )
        .value;
        assert!(v1 > 0.0 && (v2 / v1 - 2.0).abs() < 1e-12, "{v1} {v2}");
    }
}
