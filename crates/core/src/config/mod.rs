//! Configurations with their defaults, and the builders a host calls: every controller, the
//! estimators and the supervisor from typed settings and the arm's model, with no scenario
//! file (the scenario layer, sacm-io, only overlays what a file says on these defaults).
//!
//! ```
//! use sacm_core::config::{build_controller, BuildContext, ControllerSpec, PdControllerSpec};
//! use sacm_core::control::{Measurement, Reference};
//! use sacm_core::model::builtin::builtin;
//!
//! let arm = builtin("thesis-arm").unwrap();
//! let mut spec = ControllerSpec::Pd(PdControllerSpec {
//!     kp: vec![400.0; 3],
//!     kv: vec![40.0; 3],
//!     gravity_compensation: true,
//!     ..Default::default()
//! });
//! let q0 = [0.0, 0.5, -0.5];
//! let ctx = BuildContext { period: 1e-3, q0: &q0, acceleration_measured: true, path: &[] };
//! let mut pd = build_controller(&arm, &mut spec, &ctx).unwrap();
//! let y = Measurement { q: &q0, qd: &[0.0; 3], qdd: None, tau: None };
//! let r = Reference { q: &[0.1, 0.5, -0.5], qd: &[0.0; 3], qdd: &[0.0; 3] };
//! let mut tau = [0.0; 3];
//! pd.step(0.0, &y, &r, &mut tau).unwrap();
//! assert!(tau[0] > 0.0);
//! ```

mod build;
mod build_servo;
mod build_supervisor;
mod derive;
mod derive_payload;
mod derive_sensors;
mod derive_trajectory;
mod estimate_default;
mod faults;
mod gate;
mod guard;
mod sim;
mod specs;
mod supervisor_specs;

pub use build::{
    build_adaptive_law, build_controller, build_estimator, build_guarded, controller_model,
    default_kd, gains, payload_inertia, per_joint, positive, unknowns,
};
pub use build_supervisor::build_supervisor;
pub use derive::{
    apparent_inertia, check_coupled_loop, check_sampled_loop, coupled_loop_radius,
    default_act_gradient_gain, default_gradient_gain, default_lambda, default_ls_gain,
    default_pd_gains, full_scale_ratio, joint_bandwidths, sampled_loop_radius, sampling_bandwidth,
    tip_body_size,
};
pub use derive_payload::{
    adaptive_servo_factor, default_tolerance, payload_inertia_ratio, payload_scale, PRECISION,
};
pub use derive_sensors::{
    default_counts_per_rev, default_velocity_cutoff_hz, quantisation_velocity_noise,
};
pub use derive_trajectory::{exciting_harmonic, ExcitingHarmonic};
pub use estimate_default::{resolve_estimate, AUTO_ESTIMATE};
pub use faults::{FaultChoice, FaultSpec, JointRef, SensorLevels};
pub use gate::GateSpec;
pub use guard::{default_guard_window, GuardSpec};
pub use sim::{
    ActuatorSpec, DisturbanceSpec, IntegratorChoice, LimitsSpec, PlantSpec, PulseSpec, RatesSpec,
    SensorChoice, SensorSpec,
};
pub use specs::{
    AccelerationChoice, AdaptiveSpec, BoundSpec, CompositeSpec, ControllerModelSpec, EstimateSpec,
    EstimatorKind, EstimatorSpec, ForgettingKind, FrictionChoice, GainByUnit, GainSpec, LawKind,
    PayloadSpec, PdSpec,
};
pub use supervisor_specs::{
    CriterionKind, DetectionSpec, IdentificationSpec, SupervisorSpec, SwitchBackSpec, ThresholdKind,
};

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// What a builder needs besides the configuration and the arm.
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a> {
    /// Control period, s (the fixed period every `step` assumes).
    pub period: f64,
    /// The initial configuration, rad or m per joint (for defaults such as Slotine-Li's
    /// `K_D = 2 lambda_i H_ii(q0)`).
    pub q0: &'a [f64],
    /// Whether the measurement carries the joint accelerations (needed by
    /// `acceleration = measured`).
    pub acceleration_measured: bool,
    /// Configurations along the planned path, rad or m per joint (empty: none known, as in
    /// a host's own loop). The derived servo gains keep the sampled loop stable at each of
    /// them as well as at `q0` (an arm whose coupling grows along its path, the xArm7,
    /// chattered at the Nyquist rate with gains stable at `q0`); `sacm run` gives the
    /// trajectory at 1000 instants ([`crate::sim::limits::sample_path`]).
    pub path: &'a [Vec<f64>],
}

/// A PD regulator (Eq. 5.23, + integral, + gravity compensation), optionally with an
/// on-line estimator beside it (Chapter 5).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PdControllerSpec {
    /// N m/rad per joint. Default (empty): `H_ii(q0) w_i^2` ([`default_pd_gains`]).
    pub kp: Vec<f64>,
    /// N m s/rad per joint. Default (empty): `2 H_ii(q0) w_i` ([`default_pd_gains`]).
    pub kv: Vec<f64>,
    /// N m/(rad s) per joint (default 0).
    pub ki: Option<Vec<f64>>,
    /// Largest integral torque per joint, N m (anti-windup; default 0).
    pub integral_limit: Option<Vec<f64>>,
    /// Default true, as [`PdSpec::gravity_compensation`] (`false`: Eq. 5.23 as written).
    pub gravity_compensation: bool,
    pub model: ControllerModelSpec,
    /// An on-line estimator running beside the regulator (default none).
    pub estimator: Option<EstimatorSpec>,
}

impl Default for PdControllerSpec {
    fn default() -> Self {
        let pd = PdSpec::default();
        Self {
            kp: pd.kp,
            kv: pd.kv,
            ki: pd.ki,
            integral_limit: pd.integral_limit,
            gravity_compensation: pd.gravity_compensation,
            model: ControllerModelSpec::default(),
            estimator: None,
        }
    }
}

/// Computed torque (Eqs. 4.20-4.26) with `Kp = lambda^2`, `Kv = 2 lambda`.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ComputedTorqueSpec {
    /// Servo natural frequencies, rad/s per joint. Default (empty): `omega_i`
    /// ([`default_lambda`]).
    pub lambda: Vec<f64>,
    pub model: ControllerModelSpec,
    pub estimator: Option<EstimatorSpec>,
}

/// A recorded torque sequence applied open loop with zero-order hold
/// ([`crate::control::OpenLoop`]): to drive the plant as another simulator or an experiment
/// did. The controller is built from the samples `t`, `tau`; the core reads no files.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct OpenLoopSpec {
    /// Sample times, s: the first 0, strictly increasing. No default.
    pub t: Vec<f64>,
    /// One row of joint torques per sample time, N m. No default.
    pub tau: Vec<Vec<f64>>,
    /// Where the host keeps the samples instead (sacm-io: a CSV file `t, tau1, ..., tauN`,
    /// relative paths from the working directory), which it reads into `t` and `tau` before
    /// building, clearing `file`: the builder rejects a spec whose file is still unread.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub file: Option<String>,
}

/// The controller and its gains.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum ControllerSpec {
    Pd(PdControllerSpec),
    ComputedTorque(ComputedTorqueSpec),
    /// Adaptive control (Chapter 4 and the proven baselines).
    Adaptive(Box<AdaptiveSpec>),
    /// The switching supervisor (Chapters 3 and 5): PD + estimator, adaptive law, monitor.
    Supervisor(Box<SupervisorSpec>),
    /// No feedback: a recorded torque sequence.
    OpenLoop(OpenLoopSpec),
}

/// The default controller is the switching supervisor with its defaults.
impl Default for ControllerSpec {
    fn default() -> Self {
        ControllerSpec::Supervisor(Box::default())
    }
}

impl ControllerSpec {
    /// The `kind` key: `pd`, `computed-torque`, `adaptive`, `supervisor` or `open-loop`.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Pd(_) => "pd",
            ControllerSpec::ComputedTorque(_) => "computed-torque",
            ControllerSpec::Adaptive(_) => "adaptive",
            ControllerSpec::Supervisor(_) => "supervisor",
            ControllerSpec::OpenLoop(_) => "open-loop",
        }
    }
}
