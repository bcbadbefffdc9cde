//! The tables of a scenario file other than `[controller]` (the core's configurations,
//! re-exported by the parent module): model, plant, trajectory, initial state, rates,
//! sensors, actuators, disturbance, events, metrics, limits and output.

use sacm_core::config::PayloadSpec;
use serde::{Deserialize, Serialize};

fn yes() -> bool {
    true
}
fn default_control_hz() -> f64 {
    1000.0
}
fn default_bandwidth() -> f64 {
    50.0
}
fn default_max_velocity() -> f64 {
    50.0
}
fn default_rtol() -> f64 {
    1e-10
}
fn default_atol() -> f64 {
    1e-12
}
fn default_nominal_lambda() -> f64 {
    10.0
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    pub name: String,
    /// URDF joints locked at positions.
    #[serde(default)]
    pub lock: Vec<LockSpec>,
    /// Motor armature (reflected rotor inertia `Jm G^2`) per joint, kg m^2; replaces the
    /// model's (a URDF has none; the built-in PUMA 560 has Corke's). The resolved scenario
    /// spells out the values used.
    pub armature: Option<Vec<f64>>,
    /// `"generated"`: forward and inverse dynamics by the kernels generated for the model's
    /// structure when there are any (`sacm model show` names them; the built-in thesis arm
    /// has one), else by the generic recursions; `"generic"`: the generic recursions always.
    /// Both give the same results to rounding.
    #[serde(default)]
    pub kernels: KernelChoice,
}

/// See [`ModelSpec::kernels`].
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum KernelChoice {
    #[default]
    Generated,
    Generic,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LockSpec {
    pub joint: String,
    pub value: f64,
}

/// Changes of the plant's true parameters before the run.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Replaces the last body's inertia (thesis `m, e, delta`).
    pub payload: Option<PayloadSpec>,
    /// Viscous friction per joint, N m s/rad (replaces the model's).
    pub viscous: Option<Vec<f64>>,
    /// Coulomb friction per joint, N m (replaces the model's).
    pub coulomb: Option<Vec<f64>>,
}

/// The desired motion.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// Eq. 4.80; `multipliers` default to the thesis's `(10, 8), (6, 4), (2, 1)`.
    Harmonic {
        #[serde(rename = "A")]
        a: Vec<f64>,
        #[serde(rename = "B")]
        b: Vec<f64>,
        phi: Vec<f64>,
        omega: f64,
        #[serde(default)]
        multipliers: Option<Vec<[f64; 2]>>,
    },
    Setpoint {
        q: Vec<f64>,
    },
    Quintic {
        from: Vec<f64>,
        to: Vec<f64>,
        t0: f64,
        t1: f64,
    },
    /// A tip circle of the thesis arm (through its IK), in the plane of two world axes.
    CartesianCircle {
        center: [f64; 3],
        radius: f64,
        /// "xy", "xz" or "yz".
        plane: String,
        omega: f64,
        #[serde(default)]
        phase: f64,
    },
    /// A quintic straight tip line of the thesis arm.
    CartesianLine {
        from: [f64; 3],
        to: [f64; 3],
        t0: f64,
        t1: f64,
    },
}

/// Initial state relative to the reference: `q(0) = q_d(0) - error`, `qd(0) = qd_d(0)`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    pub error: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RatesSpec {
    /// Controller rate, Hz (zero-order hold of the torque).
    #[serde(default = "default_control_hz")]
    pub control_hz: f64,
    /// Integration rate, Hz: a whole multiple of `control_hz` (RK4 steps).
    #[serde(default)]
    pub integration_hz: Option<f64>,
    /// "rk4" or "dopri5" (adaptive reference).
    #[serde(default = "rk4")]
    pub integrator: String,
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    #[serde(default = "default_atol")]
    pub atol: f64,
}

fn rk4() -> String {
    "rk4".into()
}

impl Default for RatesSpec {
    fn default() -> Self {
        Self {
            control_hz: 1000.0,
            integration_hz: None,
            integrator: rk4(),
            rtol: default_rtol(),
            atol: default_atol(),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// "ideal" or "realistic".
    #[serde(default = "ideal")]
    pub kind: String,
    /// Ideal sensors only: measure joint accelerations too.
    #[serde(default)]
    pub acceleration: bool,
    #[serde(default)]
    pub counts_per_rev: Option<f64>,
    #[serde(default)]
    pub velocity_cutoff_hz: Option<f64>,
    #[serde(default)]
    pub noise_q: f64,
    #[serde(default)]
    pub noise_qd: f64,
}

fn ideal() -> String {
    "ideal".into()
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            kind: ideal(),
            acceleration: false,
            counts_per_rev: None,
            velocity_cutoff_hz: None,
            noise_q: 0.0,
            noise_qd: 0.0,
        }
    }
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Per-joint torque limit, N m.
    pub torque_limit: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Amplitude of the random opposing torque, % of the typical maximum control signal.
    #[serde(default)]
    pub amplitude_percent: f64,
    /// Bandwidth of the random sequence, Hz.
    #[serde(default = "default_bandwidth")]
    pub bandwidth_hz: f64,
    /// The typical maximum control signal per joint, N m. Resolved, when absent, as the peak
    /// |tau| of the nominal run: computed torque with `nominal_lambda`, the exact plant model,
    /// ideal sensors, no disturbance and no events, on the same trajectory and horizon.
    #[serde(default)]
    pub reference_torque: Option<Vec<f64>>,
    #[serde(default = "default_nominal_lambda")]
    pub nominal_lambda: f64,
    #[serde(default)]
    pub pulse: Vec<PulseSpec>,
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        Self {
            amplitude_percent: 0.0,
            bandwidth_hz: default_bandwidth(),
            reference_torque: None,
            nominal_lambda: default_nominal_lambda(),
            pulse: vec![],
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PulseSpec {
    pub t: f64,
    pub duration: f64,
    /// Joint number, 1-based.
    pub joint: usize,
    pub torque: f64,
}

/// An event on the plant.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EventSpec {
    /// The last link with its payload becomes the point mass `m` at `e`, `delta`.
    Payload {
        t: f64,
        m: f64,
        e: f64,
        #[serde(default)]
        delta: f64,
    },
    /// Attach a point-mass payload at `position` in a body's frame (default: the last body).
    Attach {
        t: f64,
        name: String,
        mass: f64,
        position: [f64; 3],
        #[serde(default)]
        body: Option<String>,
    },
    Detach {
        t: f64,
        name: String,
    },
    MassDrift {
        t: f64,
        rate: f64,
        until: f64,
        #[serde(default)]
        body: Option<String>,
    },
    Friction {
        t: f64,
        viscous: f64,
        coulomb: f64,
        /// Joint number, 1-based (default: every joint).
        #[serde(default)]
        joint: Option<usize>,
    },
}

impl EventSpec {
    pub fn t(&self) -> f64 {
        match self {
            EventSpec::Payload { t, .. }
            | EventSpec::Attach { t, .. }
            | EventSpec::Detach { t, .. }
            | EventSpec::MassDrift { t, .. }
            | EventSpec::Friction { t, .. } => *t,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSpec {
    pub pre_window: f64,
    pub band_factor: f64,
    pub band_floor_mm: f64,
    pub steady_window: f64,
    /// Relative band of the identification time.
    pub identification_band: f64,
    /// Floor of that band, as a fraction of the largest true value of the same unit.
    pub identification_floor: f64,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        let d = sacm_core::sim::metrics::MetricsConfig::default();
        Self {
            pre_window: d.pre_window,
            band_factor: d.band_factor,
            band_floor_mm: d.band_floor_mm,
            steady_window: d.steady_window,
            identification_band: d.identification_band,
            identification_floor: d.identification_floor,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// A joint speed above this bound (rad/s or m/s) stops the run as diverged.
    #[serde(default = "default_max_velocity")]
    pub max_velocity: f64,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        Self {
            max_velocity: default_max_velocity(),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    #[serde(default = "yes")]
    pub csv: bool,
    #[serde(default = "yes")]
    pub parquet: bool,
    #[serde(default = "yes")]
    pub plots: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            csv: true,
            parquet: true,
            plots: true,
        }
    }
}
