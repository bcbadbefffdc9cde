//! The PD regulator of Eq. 5.23, `T = Kv edot + Kp e` with `e = q_d - q`, with an optional
//! integral action `Ki z`, `zdot = e` (Section 5.3.3), clamped for anti-windup to
//! `|Ki_i z_i| <= integral_limit_i`, and optional gravity compensation `+ g_hat(q)` from the
//! controller's own model, with that model's joint friction when it has any, fed forward on
//! the reference's velocity (`b qd_d + c sign(qd_d)`: it leaves the feedback, and so the
//! loop's damping, as it is, and does not chatter at reversals; zero at a set point).
//! Measured: on the PUMA 560's cycle (Coulomb friction up to 26 N m) the tip RMS went from
//! 3.07 to 2.08 mm; the Unitree Z1 (URDF friction) runs its whole cycle (BENCHMARKS.md).

use super::{check_gains, ControlError, Controller, Measurement, Reference};
use crate::dynamics::rnea::{gravity_torque, RneaWs};
use crate::model::Model;

/// Gains and options, fixed at construction.
#[derive(Clone, Debug)]
pub struct PdConfig {
    pub kp: Vec<f64>,
    pub kv: Vec<f64>,
    /// Integral gains (all zero: no integral action).
    pub ki: Vec<f64>,
    /// Largest integral torque per joint, N m (anti-windup).
    pub integral_limit: Vec<f64>,
    /// Control period, s (the integral's step).
    pub period: f64,
}

/// PD (+ I, + gravity compensation) regulator.
pub struct Pd {
    cfg: PdConfig,
    /// The controller's model for gravity compensation, if any.
    model: Option<(Model, RneaWs)>,
    /// Integral of the servo error.
    z: Vec<f64>,
    /// The compensation torque (scratch).
    g: Vec<f64>,
}

impl Pd {
    pub fn new(
        cfg: PdConfig,
        n: usize,
        gravity_model: Option<Model>,
    ) -> Result<Self, ControlError> {
        check_gains("kp", &cfg.kp, n, false)?;
        check_gains("kv", &cfg.kv, n, false)?;
        check_gains("ki", &cfg.ki, n, true)?;
        check_gains("integral_limit", &cfg.integral_limit, n, true)?;
        if !(cfg.period.is_finite() && cfg.period > 0.0) {
            return Err(ControlError::Config {
                field: "period".into(),
                value: cfg.period.to_string(),
                expected: "> 0 s".into(),
            });
        }
        if let Some(m) = &gravity_model {
            if m.dof() != n {
                return Err(ControlError::Config {
                    field: "model".into(),
                    value: format!("{} dof", m.dof()),
                    expected: format!("{n} dof"),
                });
            }
        }
        Ok(Self {
            cfg,
            model: gravity_model.map(|m| {
                let ws = RneaWs::new(&m);
                (m, ws)
            }),
            z: vec![0.0; n],
            g: vec![0.0; n],
        })
    }
    /// The integral state.
    pub fn integral(&self) -> &[f64] {
        &self.z
    }
    /// Sets the integral state (bumpless hand-over from another controller).
    pub fn set_integral(&mut self, z: &[f64]) {
        self.z.copy_from_slice(z);
    }
    /// Bumpless transfer: sets the integral so that this regulator's torque at `(y, r)`
    /// equals `tau` (`z_i = (tau_i - Kp e_i - Kv edot_i - g_i) / Ki_i`, within the
    /// anti-windup limit; joints without integral action are left alone). Returns the
    /// largest remaining torque difference, N m (0 when the transfer is exact).
    pub fn match_torque(
        &mut self,
        y: &Measurement,
        r: &Reference,
        tau: &[f64],
    ) -> Result<f64, ControlError> {
        self.compensation(y, r)?;
        let mut gap = 0.0f64;
        for i in 0..tau.len() {
            let e = r.q[i] - y.q[i];
            let ed = r.qd[i] - y.qd[i];
            let ki = self.cfg.ki[i];
            let rest = tau[i] - self.cfg.kp[i] * e - self.cfg.kv[i] * ed - self.g[i];
            if ki > 0.0 {
                let zmax = self.cfg.integral_limit[i] / ki;
                // The step integrates once more before it applies z: pre-compensate.
                self.z[i] = (rest / ki - e * self.cfg.period).clamp(-zmax, zmax);
                gap = gap.max((rest - ki * (self.z[i] + e * self.cfg.period)).abs());
            } else {
                gap = gap.max(rest.abs());
            }
        }
        Ok(gap)
    }
    pub fn config(&self) -> &PdConfig {
        &self.cfg
    }
    /// `self.g`: the model's gravity at `q` and its joint friction at `qd_d` (module doc).
    fn compensation(&mut self, y: &Measurement, r: &Reference) -> Result<(), ControlError> {
        if let Some((m, ws)) = &mut self.model {
            gravity_torque(m, ws, y.q, &mut self.g)?;
            m.add_friction_compensation(Some(r.qd), Some(r.qd), &mut self.g);
        }
        Ok(())
    }
}

impl Controller for Pd {
    fn name(&self) -> &str {
        "pd"
    }
    fn step(
        &mut self,
        _t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        super::check_step(self.z.len(), y, r, tau)?;
        self.compensation(y, r)?;
        for i in 0..tau.len() {
            let e = r.q[i] - y.q[i];
            let ed = r.qd[i] - y.qd[i];
            let ki = self.cfg.ki[i];
            if ki > 0.0 {
                let zmax = self.cfg.integral_limit[i] / ki;
                self.z[i] = (self.z[i] + e * self.cfg.period).clamp(-zmax, zmax);
            }
            tau[i] = self.cfg.kp[i] * e + self.cfg.kv[i] * ed + ki * self.z[i] + self.g[i];
        }
        Ok(())
    }
    fn reset(&mut self) {
        self.z.iter_mut().for_each(|z| *z = 0.0);
    }
    fn view_columns(&self) -> Vec<(String, String)> {
        (1..=self.z.len())
            .map(|i| (format!("pd_integral{i}"), "rad s".to_string()))
            .collect()
    }
    fn view(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.z);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumpless_transfer_makes_the_next_pd_torque_equal_the_given_one() {
        let n = 3;
        let mut pd = Pd::new(
            PdConfig {
                kp: vec![100.0, 200.0, 50.0],
                kv: vec![10.0, 20.0, 5.0],
                ki: vec![30.0, 40.0, 0.0],
                integral_limit: vec![500.0, 500.0, 0.0],
                period: 1e-3,
            },
            n,
            None,
        )
        .unwrap();
        let (q, qd) = ([0.1, -0.2, 0.3], [0.5, 0.0, -0.5]);
        let (rq, rqd, rqdd) = ([0.12, -0.25, 0.31], [0.4, 0.1, -0.4], [0.0; 3]);
        let y = Measurement {
            q: &q,
            qd: &qd,
            qdd: None,
            tau: None,
        };
        let r = Reference {
            q: &rq,
            qd: &rqd,
            qdd: &rqdd,
        };
        let target = [12.0, -7.0, 3.0];
        let gap = pd.match_torque(&y, &r, &target).unwrap();
        let mut tau = [0.0; 3];
        pd.step(0.0, &y, &r, &mut tau).unwrap();
        // Joints with integral action match exactly; the one without keeps its gap.
        assert!((tau[0] - target[0]).abs() < 1e-9 && (tau[1] - target[1]).abs() < 1e-9);
        let plain = 50.0 * (0.31 - 0.3) + 5.0 * (-0.4 + 0.5);
        assert!((tau[2] - plain).abs() < 1e-12);
        assert!((gap - (target[2] - plain).abs()).abs() < 1e-12);
    }
}
