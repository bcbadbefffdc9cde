//! The scenario's `[[fault]]` entries ([`FaultSpec`]) and the sensors' noise levels the
//! faults and the measurement guard take from the sensor model (docs/FAULTS.md).

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use super::build::err;
use super::{
    default_counts_per_rev, default_velocity_cutoff_hz, quantisation_velocity_noise, GuardSpec,
    SensorChoice, SensorSpec,
};
use crate::control::ControlError;
use crate::model::Model;
use crate::sim::faults::{Fault, FaultKind};

/// A fault's kind (`fault.kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FaultChoice {
    /// The position and velocity sensors read NaN.
    Nan,
    /// The sensors repeat their last sample.
    Dropout,
    /// An encoder glitch of `magnitude` rad (m) for one sample.
    Spike,
    /// The position sensor freezes at its value.
    Stuck,
    /// The sensor noise multiplied by `magnitude`.
    NoiseBurst,
    /// The actuator outputs zero whatever is commanded.
    TorqueLoss,
}

/// A joint by number (1-based, as `disturbance.pulse`) or by name.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(untagged))]
pub enum JointRef {
    Number(usize),
    Name(String),
}

/// One injected fault.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FaultSpec {
    pub kind: FaultChoice,
    /// Start, s.
    pub t: f64,
    /// Length, s (> 0). Required, except for a spike, which lasts one sample (and ignores it).
    #[cfg_attr(feature = "serde", serde(default))]
    pub duration: Option<f64>,
    /// The joint; absent: every joint.
    #[cfg_attr(feature = "serde", serde(default))]
    pub joint: Option<JointRef>,
    /// A spike's size, rad (m), or a noise burst's factor; the other kinds take none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub magnitude: Option<f64>,
}

impl FaultSpec {
    /// The fault `fault[k]` of a run of `horizon` s on `model`, checked.
    pub fn resolve(&self, k: usize, model: &Model, horizon: f64) -> Result<Fault, ControlError> {
        let at = |f: &str| format!("fault[{k}].{f}");
        if !(self.t.is_finite() && (0.0..=horizon).contains(&self.t)) {
            return Err(err(at("t"), self.t, format!("a time in [0, {horizon}] s")));
        }
        let duration = match (self.kind, self.duration) {
            (FaultChoice::Spike, _) => 0.0,
            (_, Some(d)) if d.is_finite() && d > 0.0 => d,
            (_, Some(d)) => return Err(err(at("duration"), d, "a length > 0 s")),
            (_, None) => return Err(err(at("duration"), "absent", "a length > 0 s")),
        };
        let n = model.dof();
        let joint = match &self.joint {
            None => None,
            Some(JointRef::Number(j)) if (1..=n).contains(j) => Some(j - 1),
            Some(JointRef::Number(j)) => {
                return Err(err(at("joint"), j, format!("a joint number in 1..={n}")))
            }
            Some(JointRef::Name(name)) => Some(model.joint_index(name).map_err(|_| {
                err(
                    at("joint"),
                    format!("'{name}'"),
                    format!("a joint of the model: {}", model.joint_names().join(", ")),
                )
            })?),
        };
        let magnitude = |expected: &str, ok: fn(f64) -> bool| match self.magnitude {
            Some(m) if m.is_finite() && ok(m) => Ok(m),
            Some(m) => Err(err(at("magnitude"), m, expected)),
            None => Err(err(at("magnitude"), "absent", expected)),
        };
        let kind = match self.kind {
            FaultChoice::Spike => FaultKind::Spike {
                magnitude: magnitude("a glitch in rad or m, not 0", |m| m != 0.0)?,
            },
            FaultChoice::NoiseBurst => FaultKind::NoiseBurst {
                magnitude: magnitude("a factor > 0 on the sensor noise", |m| m > 0.0)?,
            },
            other => {
                if let Some(m) = self.magnitude {
                    return Err(err(
                        at("magnitude"),
                        m,
                        "none: only spike and noise-burst take a magnitude",
                    ));
                }
                match other {
                    FaultChoice::Nan => FaultKind::Nan,
                    FaultChoice::Dropout => FaultKind::Dropout,
                    FaultChoice::Stuck => FaultKind::Stuck,
                    _ => FaultKind::TorqueLoss,
                }
            }
        };
        Ok(Fault {
            kind,
            t: self.t,
            duration,
            joint,
        })
    }
}

/// What the sensors resolve and how noisy they are, per joint (the same for every joint).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorLevels {
    /// The encoder's step, rad: the realistic sensors' own, or the one the arm is derived to
    /// need ([`default_counts_per_rev`]) for ideal sensors.
    pub step: f64,
    /// That step's quantisation noise through the velocity filter, rad/s
    /// ([`quantisation_velocity_noise`]).
    pub quantisation_qd: f64,
    /// The noise the scenario states (`noise_q`, `noise_qd`; zero for ideal sensors).
    pub stated_q: f64,
    pub stated_qd: f64,
}

impl SensorLevels {
    /// The levels of `sensors` (derived defaults filled) on `model` at `q0`, every `period` s.
    pub fn of(
        sensors: &SensorSpec,
        model: &Model,
        q0: &[f64],
        period: f64,
    ) -> Result<Self, ControlError> {
        let realistic = sensors.kind == SensorChoice::Realistic;
        let (cpr, fc) = match (
            realistic,
            sensors.counts_per_rev,
            sensors.velocity_cutoff_hz,
        ) {
            (true, Some(c), Some(f)) => (c, f),
            _ => {
                let fc = default_velocity_cutoff_hz(period);
                (default_counts_per_rev(model, q0, period, fc)?, fc)
            }
        };
        let step = std::f64::consts::TAU / cpr;
        let stated = |v: f64| if realistic { v } else { 0.0 };
        Ok(Self {
            step,
            quantisation_qd: quantisation_velocity_noise(step, period, fc),
            stated_q: stated(sensors.noise_q),
            stated_qd: stated(sensors.noise_qd),
        })
    }

    /// A noise burst's unit, position and velocity: the stated noise, else the step's
    /// quantisation noise (`step / sqrt(12)`, and through the velocity filter).
    pub fn burst_unit(&self) -> (f64, f64) {
        let q = if self.stated_q > 0.0 {
            self.stated_q
        } else {
            self.step / 12f64.sqrt()
        };
        let qd = if self.stated_qd > 0.0 {
            self.stated_qd
        } else {
            self.quantisation_qd
        };
        (q, qd)
    }

    /// The guard's sensor fields from these levels where the guard does not state them: a
    /// valid position is within the step plus three deviations of the stated noise, a valid
    /// velocity's noise the quantisation's and the stated one together.
    pub fn fill_guard(&self, guard: &mut GuardSpec, n: usize) {
        if guard.position_tolerance.is_empty() {
            guard.position_tolerance = vec![self.step + 3.0 * self.stated_q; n];
        }
        if guard.velocity_noise.is_empty() {
            guard.velocity_noise = vec![self.quantisation_qd.hypot(self.stated_qd); n];
        }
    }
}
