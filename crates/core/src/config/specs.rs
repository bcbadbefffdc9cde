//! The host-facing configurations of every controller and estimator, with their defaults.
//!
//! Each default is stated once, on its field (`Default` implementations below), with its
//! unit. Field names are the scenario keys (`controller.estimator.filter_hz`, ...), so a
//! TOML scenario, Rust code and error messages use one set of names; with the `serde`
//! feature every struct deserializes with all fields optional, laid over these defaults.
//! Fields that are `Option` are derived from the arm or from another field when `None`
//! ([`super::build_controller`] writes what it derived back, so a resolved configuration
//! spells out every value it ran with).

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use crate::estimation::{BoundsMode, EnergyDiscretisation};
// Lives with the friction columns it chooses, in the parameterization.
pub use crate::estimation::FrictionChoice;

/// A point-mass payload on the last body (the thesis's `m`, `e`, `delta`): mass `m` (kg) at
/// distance `e` (m) from the last joint, misaligned by `delta` (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PayloadSpec {
    pub m: f64,
    pub e: f64,
    #[cfg_attr(feature = "serde", serde(default))]
    pub delta: f64,
}

/// What a controller believes, when it differs from the plant it is built from.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ControllerModelSpec {
    /// Replaces the last body's inertia (default: the plant's).
    pub payload: Option<PayloadSpec>,
    /// Scales every body's inertial parameters (after `payload`): a model with no a priori
    /// knowledge to speak of (Section 4.6.4). Default: 1 (unscaled).
    pub scale: Option<f64>,
}

/// Which bodies are estimated: `"last-body"`, `"all"`, or a list of body names
/// (and single parameters as `body.param`); or the payload on the tip body (the body of the
/// model's tip frame) beyond its own a priori inertia: `"payload"` (a rigid body, 10
/// parameters) or `"payload-point-mass"` (mass and first moment; its inertia follows).
/// Default `"auto"`: `"payload"` on an arm loaded from a URDF or a published description
/// (the PUMA 560, a DH table), `"last-body"` otherwise (the builders write the choice back,
/// [`super::resolve_estimate`]).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(untagged))]
pub enum EstimateSpec {
    Named(String),
    Bodies(Vec<String>),
}

impl Default for EstimateSpec {
    fn default() -> Self {
        EstimateSpec::Named(super::AUTO_ESTIMATE.into())
    }
}

/// A gain per estimated parameter: one number for all, a list (in the order of the
/// parameter names), or one number per kind of parameter.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(untagged))]
pub enum GainSpec {
    Scalar(f64),
    List(Vec<f64>),
    ByUnit(GainByUnit),
}

/// The default, an empty list, stands for the gain derived from the arm
/// ([`super::default_ls_gain`], [`super::default_gradient_gain`]); the builder writes the
/// derived gain back.
impl Default for GainSpec {
    fn default() -> Self {
        GainSpec::List(Vec::new())
    }
}

/// Gains by the unit of the parameter: mass kg, first moments kg m, second moments kg m^2,
/// friction coefficients (N m s/rad or N m; default: the `kg` gain).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct GainByUnit {
    pub kg: f64,
    pub kg_m: f64,
    pub kg_m2: f64,
    #[cfg_attr(feature = "serde", serde(default))]
    pub friction: Option<f64>,
}

/// A priori bounds on one estimated parameter (named as in `sacm model show`'s list:
/// `body.m`, `body.mc_x`, ..., `joint.coulomb`).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct BoundSpec {
    pub param: String,
    pub lower: f64,
    pub upper: f64,
}

/// The on-line least-squares estimators (Chapter 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum EstimatorKind {
    /// Filtered torque regressor, n equations per sample (identifies faster and with less
    /// bias than the energy form, docs/ADAPTATION.md).
    Torque,
    /// The thesis's energy estimator, one power equation per sample.
    Energy,
}

/// Forgetting of a least-squares gain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ForgettingKind {
    /// Eq. 5.38: forgets only while `||Gamma|| < k0`.
    BoundedGain,
    /// Constant rate (winds up without excitation).
    Exponential,
    /// Plain least squares.
    None,
}

/// An on-line least-squares estimator.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct EstimatorSpec {
    /// Default `torque` (docs/ADAPTATION.md: faster and less biased than the thesis's
    /// `energy`).
    pub kind: EstimatorKind,
    /// Energy estimator: `increments` (exact, default) or `thesis` (as written).
    pub discretisation: EnergyDiscretisation,
    /// Bandwidth of the filter `1 / (s + lambda_f)`, `lambda_f = 2 pi filter_hz`, Hz
    /// (default 5).
    pub filter_hz: f64,
    /// `Gamma(0)`: one number (times the identity) or per parameter. Default: a prior worth
    /// one control period of data ([`super::default_ls_gain`]).
    pub gamma0: GainSpec,
    /// Default `bounded-gain` (Eq. 5.38).
    pub forgetting: ForgettingKind,
    /// Forgetting rate, 1/s (default 1).
    pub lambda0: f64,
    /// Gain bound `k0` (default `100 ||Gamma(0)||_F`).
    pub k0: Option<f64>,
    /// Default `auto` ([`EstimateSpec`]).
    pub estimate: EstimateSpec,
    /// Friction columns (default `auto`: Coulomb, which also absorbs the mean of a
    /// disturbance opposing the motion, and viscous where the model has viscous friction).
    pub friction: FrictionChoice,
    /// Default `project`.
    pub bounds_mode: BoundsMode,
    /// Default none.
    pub bounds: Vec<BoundSpec>,
    /// The a priori model the estimator starts from (default: the controller's).
    pub model: ControllerModelSpec,
    /// The innovation gate on the rows (default on, its fields derived:
    /// [`super::GateSpec`]).
    pub gate: super::GateSpec,
}

impl Default for EstimatorSpec {
    fn default() -> Self {
        Self {
            kind: EstimatorKind::Torque,
            discretisation: EnergyDiscretisation::Increments,
            filter_hz: 5.0,
            gamma0: GainSpec::default(),
            forgetting: ForgettingKind::BoundedGain,
            lambda0: 1.0,
            k0: None,
            estimate: EstimateSpec::default(),
            friction: FrictionChoice::Auto,
            bounds_mode: BoundsMode::Project,
            bounds: Vec::new(),
            model: ControllerModelSpec::default(),
            gate: super::GateSpec::default(),
        }
    }
}

/// The PD regulator of Eq. 5.23 (the supervisor's PD mode).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PdSpec {
    /// Proportional gains, N m/rad per joint. Default (empty): `H_ii(q0) w_i^2`
    /// ([`super::default_pd_gains`]).
    pub kp: Vec<f64>,
    /// Derivative gains, N m s/rad per joint. Default (empty): `2 H_ii(q0) w_i`.
    pub kv: Vec<f64>,
    /// Integral gains, N m/(rad s) per joint (default 0).
    pub ki: Option<Vec<f64>>,
    /// Largest integral torque per joint, N m (anti-windup; default 0).
    pub integral_limit: Option<Vec<f64>>,
    /// Gravity compensation from the controller's model, with its joint friction fed forward
    /// on the reference's velocity. Default true: the regulator of Takegaki and Arimoto,
    /// whose equilibrium is the set-point itself; `false` is Eq. 5.23 as written, whose
    /// equilibrium is off by `Kp^-1 g(q)` (measured on the Panda's default trajectory: 289
    /// against 66.1 mm tip RMS, docs/DEFAULTS.md).
    pub gravity_compensation: bool,
}

impl Default for PdSpec {
    fn default() -> Self {
        Self {
            kp: Vec::new(),
            kv: Vec::new(),
            ki: None,
            integral_limit: None,
            gravity_compensation: true,
        }
    }
}

/// The adaptive laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum LawKind {
    /// Eq. 4.77, the thesis's `Omega` law.
    Thesis,
    CraigHsuSastry,
    SlotineLi,
    /// Slotine-Li with a prediction-error term (the default: measured better,
    /// docs/ADAPTATION.md).
    Composite,
}

/// Where the adaptive computed-torque laws take the joint acceleration from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum AccelerationChoice {
    /// `measured` where the sensors deliver the acceleration, else `filtered` (resolved
    /// when the law is built and written back).
    Auto,
    /// From the sensors (needs them to deliver it).
    Measured,
    /// A filtered derivative of the velocity.
    Filtered,
}

/// The adaptive controller: the law and its gains. Fields a law does not use are ignored
/// (so one configuration can switch laws).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct AdaptiveSpec {
    /// Default `composite`.
    pub law: LawKind,
    /// Servo natural frequencies (computed-torque laws) or `Lambda` (Slotine-Li), rad/s per
    /// joint. Default (empty): `omega_i` ([`super::default_lambda`]).
    pub lambda: Vec<f64>,
    /// Thesis: diagonals of `P_A`, `P_B` (default 1 and 0.01).
    pub p_a: Option<Vec<f64>>,
    pub p_b: Option<Vec<f64>>,
    /// Craig-Hsu-Sastry: `psi`, rad/s (default `lambda / 2`; must be `< 2 lambda`).
    pub psi: Option<Vec<f64>>,
    /// Slotine-Li / composite: `K_D`, N m s/rad (default `2 lambda_i H_ii(q0)` of the
    /// controller's model, [`super::default_kd`]).
    pub kd: Option<Vec<f64>>,
    /// Adaptation gain (composite: the initial least-squares gain `P(0)`). Default: the
    /// gradient gain derived from the arm ([`super::default_gradient_gain`]; the thesis law
    /// and Craig-Hsu-Sastry through their own error signal,
    /// [`super::default_act_gradient_gain`]).
    pub gamma: GainSpec,
    /// Default `auto`: `measured` with sensors that deliver the acceleration
    /// (`BuildContext::acceleration_measured`), else `filtered`.
    pub acceleration: AccelerationChoice,
    /// Bandwidth of the velocity filter that gives the acceleration, Hz (default 20 when
    /// `acceleration = filtered`).
    pub acceleration_filter_hz: Option<f64>,
    /// Model and adaptation every this many servo periods (default 1).
    pub adapt_every: usize,
    /// Default `auto` ([`EstimateSpec`]).
    pub estimate: EstimateSpec,
    /// Default `none`.
    pub friction: FrictionChoice,
    /// Default `project` (the thesis resets).
    pub bounds_mode: BoundsMode,
    pub bounds: Vec<BoundSpec>,
    /// Composite adaptation's prediction-error part (default [`CompositeSpec::default`]).
    pub composite: Option<CompositeSpec>,
    pub model: ControllerModelSpec,
}

impl Default for AdaptiveSpec {
    fn default() -> Self {
        Self {
            law: LawKind::Composite,
            lambda: Vec::new(),
            p_a: None,
            p_b: None,
            psi: None,
            kd: None,
            gamma: GainSpec::default(),
            acceleration: AccelerationChoice::Auto,
            acceleration_filter_hz: None,
            adapt_every: 1,
            estimate: EstimateSpec::default(),
            friction: FrictionChoice::None,
            bounds_mode: BoundsMode::Project,
            bounds: Vec::new(),
            composite: None,
            model: ControllerModelSpec::default(),
        }
    }
}

/// Composite adaptation: weight of the prediction error and the torque estimator's filter
/// and forgetting.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CompositeSpec {
    /// Weight of the prediction error, 1 (default 1).
    pub weight: f64,
    /// Filter bandwidth, Hz (default 5).
    pub filter_hz: f64,
    /// Default `bounded-gain`.
    pub forgetting: ForgettingKind,
    /// Forgetting rate, 1/s (default 1).
    pub lambda0: f64,
    /// Gain bound (default `10 ||P(0)||_F`).
    pub k0: Option<f64>,
}

impl Default for CompositeSpec {
    fn default() -> Self {
        Self {
            weight: 1.0,
            filter_hz: 5.0,
            forgetting: ForgettingKind::BoundedGain,
            lambda0: 1.0,
            k0: None,
        }
    }
}
