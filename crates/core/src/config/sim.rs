//! The simulated loop's configurations with their defaults: rates and integrator, sensors,
//! actuators, disturbance, the plant's parameter changes and the divergence bound. Each
//! builds its `sim` part and checks its fields, naming them by their scenario keys
//! (`sensors.counts_per_rev`). The scenario layer only overlays what a file says.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use super::build::{err, per_joint, positive};
use super::specs::PayloadSpec;
use crate::model::Model;
use crate::signals::ControlError;
use crate::sim::actuators::Actuators;
use crate::sim::disturbance::{Disturbance, Pulse};
use crate::sim::integrator_choice::{assess, Needed};
use crate::sim::runner::IntegratorKind;
use crate::sim::sensors::{SensorKind, Sensors};

/// How the plant is integrated between control instants (docs/PLANT.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum IntegratorChoice {
    /// RK4 where it is stable and more accurate than the implicit step for the plant's
    /// damping and friction, else the implicit step (`sim::integrator_choice::assess`);
    /// resolved before the run and written back.
    #[default]
    Auto,
    /// Classical RK4, `integration_hz / control_hz` equal steps per control period; friction
    /// explicit.
    Rk4,
    /// Semi-implicit Euler with implicit damping and Coulomb friction as a friction-loss
    /// problem (`sim::implicit`), `integration_hz / control_hz` steps per period.
    Implicit,
    /// Adaptive Dormand-Prince 5(4) with `rtol`, `atol` (reference solutions).
    Dopri5,
}

/// Control and integration rates.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RatesSpec {
    /// Controller rate, Hz (zero-order hold of the torque). Default 1000.
    pub control_hz: f64,
    /// Integration rate, Hz: a whole multiple of `control_hz` (RK4 or implicit steps).
    /// Default `control_hz` (one step per control period).
    pub integration_hz: Option<f64>,
    /// Default `auto`.
    pub integrator: IntegratorChoice,
    /// Relative tolerance of Dormand-Prince. Default 1e-10.
    pub rtol: f64,
    /// Absolute tolerance of Dormand-Prince. Default 1e-12.
    pub atol: f64,
}

impl Default for RatesSpec {
    fn default() -> Self {
        Self {
            control_hz: 1000.0,
            integration_hz: None,
            integrator: IntegratorChoice::Auto,
            rtol: 1e-10,
            atol: 1e-12,
        }
    }
}

impl RatesSpec {
    /// The control period (s) and the integration steps per period, checked; writes the
    /// integration rate used into `integration_hz`.
    pub fn period_and_substeps(&mut self) -> Result<(f64, usize), ControlError> {
        positive("rates.control_hz", self.control_hz)?;
        let integration_hz = self.integration_hz.unwrap_or(self.control_hz);
        positive("rates.integration_hz", integration_hz)?;
        let ratio = integration_hz / self.control_hz;
        let substeps = ratio.round();
        if substeps < 1.0 || (ratio - substeps).abs() > 1e-9 * ratio {
            return Err(err(
                "rates.integration_hz",
                integration_hz,
                format!(
                    "a whole multiple of rates.control_hz = {} (the control period must be a \
                     whole number of integration steps)",
                    self.control_hz
                ),
            ));
        }
        self.integration_hz = Some(integration_hz);
        Ok((1.0 / self.control_hz, substeps as usize))
    }
    /// The control period (s) and the integrator, checked. `auto` is resolved for `plant`
    /// (with the friction it will have) at the `configurations` the arm goes through, and
    /// written back as the choice made.
    pub fn build<'a>(
        &mut self,
        plant: &Model,
        configurations: impl IntoIterator<Item = &'a [f64]>,
    ) -> Result<(f64, IntegratorKind), ControlError> {
        let (period, substeps) = self.period_and_substeps()?;
        if self.integrator == IntegratorChoice::Auto {
            let a = assess(plant, period / substeps as f64, configurations).map_err(|e| {
                err(
                    "rates.integrator",
                    "'auto'",
                    format!("a plant whose damping can be assessed ({e})"),
                )
            })?;
            self.integrator = match a.needed {
                Needed::Rk4 => IntegratorChoice::Rk4,
                Needed::Implicit => IntegratorChoice::Implicit,
            };
        }
        let integrator = match self.integrator {
            IntegratorChoice::Rk4 | IntegratorChoice::Auto => IntegratorKind::Rk4 { substeps },
            IntegratorChoice::Implicit => IntegratorKind::Implicit { substeps },
            IntegratorChoice::Dopri5 => {
                positive("rates.rtol", self.rtol)?;
                positive("rates.atol", self.atol)?;
                IntegratorKind::DormandPrince {
                    rtol: self.rtol,
                    atol: self.atol,
                }
            }
        };
        Ok((period, integrator))
    }
}

/// Which sensor model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum SensorChoice {
    /// Exact `q`, `qd` (and `qdd` with `acceleration`).
    #[default]
    Ideal,
    /// Encoder quantisation, filtered differentiation, seeded noise (`sim::sensors`).
    Realistic,
}

/// The sensors.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SensorSpec {
    /// Default ideal.
    pub kind: SensorChoice,
    /// Ideal sensors only: measure joint accelerations too. Default false.
    pub acceleration: bool,
    /// Encoder counts per revolution (realistic sensors). Default: the smallest power of two
    /// whose quantisation noise, through the PD regulator's damping, stays within the
    /// precision asked of the payload ([`super::default_counts_per_rev`]).
    pub counts_per_rev: Option<f64>,
    /// Cut-off of the velocity filter, Hz (realistic sensors). Default: the filter that
    /// delays as much as the hold at the sampling bandwidth's crossover (310 Hz at 1 kHz,
    /// [`super::default_velocity_cutoff_hz`]).
    pub velocity_cutoff_hz: Option<f64>,
    /// Standard deviation of the position noise, rad or m. Default 0.
    pub noise_q: f64,
    /// Standard deviation of the velocity noise, rad/s or m/s. Default 0.
    pub noise_qd: f64,
    /// The measured torque is each joint's (joint torque sensors) rather than what the drives
    /// report (their command after the limits; the two differ under a `torque-loss` fault).
    /// Default false.
    pub joint_torque: bool,
}

impl SensorSpec {
    /// Fills the realistic sensors' derived defaults for `model` at `q0` sampled every
    /// `period` s (written back; nothing for ideal sensors).
    pub fn derive_defaults(
        &mut self,
        model: &Model,
        q0: &[f64],
        period: f64,
    ) -> Result<(), ControlError> {
        if self.kind != SensorChoice::Realistic {
            return Ok(());
        }
        let fc = *self
            .velocity_cutoff_hz
            .get_or_insert_with(|| super::default_velocity_cutoff_hz(period));
        if self.counts_per_rev.is_none() && fc.is_finite() && fc > 0.0 {
            self.counts_per_rev = Some(super::default_counts_per_rev(model, q0, period, fc)?);
        }
        Ok(())
    }
    /// The sensor model, checked.
    pub fn kind(&self) -> Result<SensorKind, ControlError> {
        match self.kind {
            SensorChoice::Ideal => Ok(SensorKind::Ideal {
                acceleration: self.acceleration,
            }),
            SensorChoice::Realistic => {
                let cpr = self.counts_per_rev.ok_or_else(|| {
                    err(
                        "sensors.counts_per_rev",
                        "absent",
                        "encoder counts per revolution (> 0) for realistic sensors",
                    )
                })?;
                positive("sensors.counts_per_rev", cpr)?;
                let fc = self.velocity_cutoff_hz.ok_or_else(|| {
                    err(
                        "sensors.velocity_cutoff_hz",
                        "absent",
                        "the velocity filter's cut-off (> 0 Hz)",
                    )
                })?;
                positive("sensors.velocity_cutoff_hz", fc)?;
                for (k, v) in [
                    ("sensors.noise_q", self.noise_q),
                    ("sensors.noise_qd", self.noise_qd),
                ] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(err(k, v, "a standard deviation >= 0"));
                    }
                }
                if self.acceleration {
                    return Err(err(
                        "sensors.acceleration",
                        true,
                        "false: realistic sensors measure no acceleration",
                    ));
                }
                Ok(SensorKind::Realistic {
                    counts_per_rev: cpr,
                    velocity_cutoff_hz: fc,
                    noise_q: self.noise_q,
                    noise_qd: self.noise_qd,
                })
            }
        }
    }
    /// The sensors of `n` joints sampled every `period` s, their noise seeded by `seed`.
    pub fn build(&self, n: usize, period: f64, seed: u64) -> Result<Sensors, ControlError> {
        let mut s = Sensors::new(self.kind()?, n, period, seed);
        s.joint_torque = self.joint_torque;
        Ok(s)
    }
}

/// The actuators.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ActuatorSpec {
    /// Per-joint torque limit, N m (or N). Default: the model's effort limits (URDF `<limit
    /// effort>`; infinite where a joint has none); unlimited when it gives none.
    pub torque_limit: Option<Vec<f64>>,
}

impl ActuatorSpec {
    /// The actuators of `model`'s joints, checked; `torque_limit` defaults to the model's
    /// effort limits (infinite on joints without one) when it gives any, and is written back.
    pub fn build(&mut self, model: &Model) -> Result<Actuators, ControlError> {
        let n = model.dof();
        if self.torque_limit.is_none() {
            self.torque_limit = crate::sim::limits::effort_limits(model);
        }
        if let Some(l) = &self.torque_limit {
            per_joint("actuators.torque_limit", l, n)?;
            for (i, &x) in l.iter().enumerate() {
                positive(&format!("actuators.torque_limit[{i}]"), x)?;
            }
        }
        Ok(Actuators::new(n, self.torque_limit.clone()))
    }
}

/// A rectangular torque pulse on one joint.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PulseSpec {
    /// Start, s.
    pub t: f64,
    /// Length, s (> 0).
    pub duration: f64,
    /// Joint number, 1-based.
    pub joint: usize,
    /// N m (or N).
    pub torque: f64,
}

/// The disturbance: the thesis's random opposing torque (`sim::disturbance`) and pulses.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DisturbanceSpec {
    /// Amplitude of the random opposing torque, % of the typical maximum control signal.
    /// Default 0.
    pub amplitude_percent: f64,
    /// Bandwidth of the random sequence, Hz. Default 50.
    pub bandwidth_hz: f64,
    /// The typical maximum control signal per joint, N m. Resolved, when absent, as the peak
    /// |tau| of the nominal run: computed torque with `nominal_lambda`, the exact plant model,
    /// ideal sensors, no disturbance and no events, on the same trajectory and horizon.
    pub reference_torque: Option<Vec<f64>>,
    /// The nominal run's `lambda`, rad/s. Default 10.
    pub nominal_lambda: f64,
    /// Default none.
    pub pulse: Vec<PulseSpec>,
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        Self {
            amplitude_percent: 0.0,
            bandwidth_hz: 50.0,
            reference_torque: None,
            nominal_lambda: 10.0,
            pulse: vec![],
        }
    }
}

impl DisturbanceSpec {
    /// Checks the fields that need no reference torque: the amplitude, the bandwidth and the
    /// pulses on `n` joints.
    pub fn check(&self, n: usize) -> Result<(), ControlError> {
        if !(self.amplitude_percent.is_finite() && self.amplitude_percent >= 0.0) {
            return Err(err(
                "disturbance.amplitude_percent",
                self.amplitude_percent,
                "a percentage >= 0",
            ));
        }
        positive("disturbance.bandwidth_hz", self.bandwidth_hz)?;
        for (k, p) in self.pulse.iter().enumerate() {
            if p.joint == 0 || p.joint > n {
                return Err(err(
                    format!("disturbance.pulse[{k}].joint"),
                    p.joint,
                    format!("a joint number in 1..={n}"),
                ));
            }
            positive(&format!("disturbance.pulse[{k}].duration"), p.duration)?;
        }
        Ok(())
    }
    /// Whether the random torque needs the reference torque (a positive amplitude).
    pub fn needs_reference(&self) -> bool {
        self.amplitude_percent > 0.0
    }
    /// The disturbance on `n` joints, with `reference` the typical maximum control signal
    /// (used when the amplitude is positive: `reference_torque` if given, else the caller's
    /// nominal peak), its sequence seeded by `seed`. Writes the reference used into
    /// `reference_torque`.
    pub fn build(
        &mut self,
        n: usize,
        reference: Option<Vec<f64>>,
        seed: u64,
    ) -> Result<Disturbance, ControlError> {
        self.check(n)?;
        let amplitude = if self.needs_reference() {
            let reference = match (&self.reference_torque, reference) {
                (Some(r), _) => {
                    per_joint("disturbance.reference_torque", r, n)?;
                    r.clone()
                }
                (None, Some(r)) => r,
                (None, None) => {
                    return Err(err(
                        "disturbance.reference_torque",
                        "absent",
                        "the typical maximum control signal per joint (N m), needed by \
                         amplitude_percent > 0",
                    ))
                }
            };
            let a = reference
                .iter()
                .map(|r| r * self.amplitude_percent / 100.0)
                .collect();
            self.reference_torque = Some(reference);
            a
        } else {
            vec![0.0; n]
        };
        let pulses = self
            .pulse
            .iter()
            .map(|p| Pulse {
                t: p.t,
                duration: p.duration,
                joint: p.joint - 1,
                torque: p.torque,
            })
            .collect();
        Ok(Disturbance::new(amplitude, self.bandwidth_hz, pulses, seed))
    }
}

/// Changes of the plant's true parameters before the run.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PlantSpec {
    /// Replaces the last body's inertia (thesis `m, e, delta`). Default: the model's.
    pub payload: Option<PayloadSpec>,
    /// Viscous friction per joint, N m s/rad (replaces the model's).
    pub viscous: Option<Vec<f64>>,
    /// Coulomb friction per joint, N m (replaces the model's).
    pub coulomb: Option<Vec<f64>>,
}

impl PlantSpec {
    /// Applies the changes to the plant's model, checked.
    pub fn apply(&self, model: &mut Model) -> Result<(), ControlError> {
        let n = model.dof();
        if let Some(p) = &self.payload {
            positive("plant.payload.m", p.m)?;
            let inertia = super::payload_inertia(model, p);
            model
                .set_body_inertia(n - 1, inertia)
                .map_err(|e| err("plant.payload", e, "a physically consistent payload"))?;
        }
        for (name, v, viscous) in [
            ("plant.viscous", &self.viscous, true),
            ("plant.coulomb", &self.coulomb, false),
        ] {
            if let Some(v) = v {
                per_joint(name, v, n)?;
                for (i, &x) in v.iter().enumerate() {
                    let mut f = model.joints()[i].friction;
                    if viscous {
                        f.viscous = x;
                    } else {
                        f.coulomb = x;
                    }
                    model
                        .set_friction(i, f)
                        .map_err(|_| err(format!("{name}[{i}]"), x, "a finite number >= 0"))?;
                }
            }
        }
        Ok(())
    }
}

/// Bounds that stop a run as diverged.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LimitsSpec {
    /// A joint speed above this bound (rad/s or m/s) stops the run as diverged, on joints
    /// without a `velocity` bound. Default 50.
    pub max_velocity: f64,
    /// Per-joint divergence bounds, rad/s or m/s. Default: the model's velocity limits (URDF
    /// `<limit velocity>`; `max_velocity` where a joint has none); absent when it gives none.
    pub velocity: Option<Vec<f64>>,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        Self {
            max_velocity: 50.0,
            velocity: None,
        }
    }
}

impl LimitsSpec {
    /// The divergence bound, checked.
    pub fn max_velocity(&self) -> Result<f64, ControlError> {
        positive("limits.max_velocity", self.max_velocity)?;
        Ok(self.max_velocity)
    }
    /// The per-joint bounds of `model`'s joints, checked (defaulted from the model and
    /// written back).
    pub fn velocity_bound(&mut self, model: &Model) -> Result<Option<Vec<f64>>, ControlError> {
        let fallback = self.max_velocity()?;
        if self.velocity.is_none() {
            self.velocity = crate::sim::limits::velocity_limits(model, fallback);
        }
        if let Some(v) = &self.velocity {
            per_joint("limits.velocity", v, model.dof())?;
            for (i, &x) in v.iter().enumerate() {
                positive(&format!("limits.velocity[{i}]"), x)?;
            }
        }
        Ok(self.velocity.clone())
    }
}
