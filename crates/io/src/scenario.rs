//! Scenario files (TOML): everything a run needs, with unknown keys rejected (with line and
//! column) and every default spelled out in the resolved form written next to the results.

use serde::{Deserialize, Serialize};

use crate::LoadError;

fn default_seed() -> u64 {
    1
}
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

/// A whole scenario.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Horizon, s.
    pub duration: f64,
    /// Seed of every random generator of the run (sensors, disturbance).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The plant's model (built-in name, .urdf or DH .toml; relative paths from the working
    /// directory).
    pub model: ModelSpec,
    #[serde(default)]
    pub plant: PlantSpec,
    pub controller: ControllerSpec,
    pub trajectory: TrajectorySpec,
    #[serde(default)]
    pub initial: InitialSpec,
    #[serde(default)]
    pub rates: RatesSpec,
    #[serde(default)]
    pub sensors: SensorSpec,
    #[serde(default)]
    pub actuators: ActuatorSpec,
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    #[serde(default, rename = "event")]
    pub events: Vec<EventSpec>,
    #[serde(default)]
    pub metrics: MetricsSpec,
    #[serde(default)]
    pub limits: LimitsSpec,
    #[serde(default)]
    pub output: OutputSpec,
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

/// The thesis's payload description: the last link with its payload is a point mass `m` at
/// distance `e` from the last joint, misaligned by `delta`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    pub m: f64,
    pub e: f64,
    #[serde(default)]
    pub delta: f64,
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

/// What the controller believes, when it differs from the plant at `t = 0`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerModelSpec {
    pub payload: Option<PayloadSpec>,
    /// Scales every body's inertial parameters (after `payload`): a model with no a priori
    /// knowledge to speak of (Section 4.6.4).
    pub scale: Option<f64>,
}

/// The controller and its gains.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// Eq. 5.23 (+ integral, + gravity compensation).
    Pd {
        kp: Vec<f64>,
        kv: Vec<f64>,
        #[serde(default)]
        ki: Option<Vec<f64>>,
        /// Largest integral torque per joint, N m (anti-windup).
        #[serde(default)]
        integral_limit: Option<Vec<f64>>,
        #[serde(default)]
        gravity_compensation: bool,
        #[serde(default)]
        model: ControllerModelSpec,
        /// An on-line estimator running beside the regulator (Chapter 5).
        #[serde(default)]
        estimator: Option<EstimatorSpec>,
    },
    /// Eqs. 4.20-4.26 with `Kp = lambda^2`, `Kv = 2 lambda`.
    ComputedTorque {
        lambda: Vec<f64>,
        #[serde(default)]
        model: ControllerModelSpec,
        #[serde(default)]
        estimator: Option<EstimatorSpec>,
    },
    /// Adaptive control (Chapter 4 and the proven baselines).
    Adaptive(Box<AdaptiveSpec>),
    /// The switching supervisor (Chapters 3 and 5): PD + estimator, adaptive law, monitor.
    Supervisor(Box<SupervisorSpec>),
}

impl ControllerSpec {
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Pd { .. } => "pd",
            ControllerSpec::ComputedTorque { .. } => "computed-torque",
            ControllerSpec::Adaptive(_) => "adaptive",
            ControllerSpec::Supervisor(_) => "supervisor",
        }
    }
}

fn default_law() -> String {
    "composite".into()
}
fn default_estimate() -> EstimateSpec {
    EstimateSpec::Named("last-body".into())
}
fn default_bounds_mode() -> String {
    "project".into()
}
fn default_acceleration() -> String {
    "measured".into()
}
fn one() -> usize {
    1
}
fn default_friction_none() -> String {
    "none".into()
}
fn default_friction_estimator() -> String {
    "coulomb".into()
}
fn default_estimator_kind() -> String {
    "torque".into()
}
fn default_discretisation() -> String {
    "increments".into()
}
fn default_filter_hz() -> f64 {
    5.0
}
fn default_forgetting() -> String {
    "bounded-gain".into()
}
fn default_lambda0() -> f64 {
    1.0
}
fn default_weight() -> f64 {
    1.0
}

/// Which bodies are estimated: `"last-body"`, `"all"`, or a list of body names.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum EstimateSpec {
    Named(String),
    Bodies(Vec<String>),
}

/// The PD regulator of the supervisor's PD mode (Eq. 5.23).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PdSpec {
    pub kp: Vec<f64>,
    pub kv: Vec<f64>,
    #[serde(default)]
    pub ki: Option<Vec<f64>>,
    #[serde(default)]
    pub integral_limit: Option<Vec<f64>>,
    #[serde(default)]
    pub gravity_compensation: bool,
}

fn default_start() -> String {
    "pd".into()
}
fn default_blend() -> f64 {
    0.05
}
fn default_true() -> bool {
    true
}
fn default_hand_back() -> String {
    "estimator".into()
}

/// The switching supervisor. Every default is written back when the scenario is resolved.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSpec {
    /// `"pd"` (Section 3.4) or `"adaptive"`.
    #[serde(default = "default_start")]
    pub start: String,
    /// Torque blending window after a switch, s.
    #[serde(default = "default_blend")]
    pub blend: f64,
    /// Which estimate the estimator continues from after adaptive -> PD: `"estimator"`
    /// (its own) or `"adaptive"`.
    #[serde(default = "default_hand_back")]
    pub hand_back: String,
    /// In adaptive mode, pause the estimator when the law identifies by itself (composite):
    /// the law's prediction error feeds the detector and its estimate is handed back.
    #[serde(default = "default_true")]
    pub pause_estimator: bool,
    /// The a priori model (PD gravity compensation, estimator, adaptive law, criterion).
    #[serde(default)]
    pub model: ControllerModelSpec,
    pub pd: PdSpec,
    pub estimator: EstimatorSpec,
    pub adaptive: AdaptiveSpec,
    #[serde(default)]
    pub detection: DetectionSpec,
    #[serde(default)]
    pub switch_back: SwitchBackSpec,
    /// Identification phase after PD -> adaptive (Section 6.1.3; default 2 s at 3x the
    /// adaptation gain; `duration = 0` switches straight to the tracking gain).
    #[serde(default)]
    pub identification: Option<IdentificationSpec>,
}

/// Abrupt-change detection (adaptive -> PD).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DetectionSpec {
    /// `"reference-residual"` (the default: the prediction error's rows against a reference
    /// estimate that lags the adaptive one, rows of reversing joints left out;
    /// docs/SUPERVISOR.md), `"residual"` (the prediction error itself), `"normalized-residual"`
    /// (each row over its quiet level) or `"tracking"` (`|edot + Lambda e|`).
    pub signal: Option<String>,
    /// Moving-average window, s (default 0.05).
    pub window: Option<f64>,
    /// Alarm above `factor` x baseline (default 4)...
    pub factor: Option<f64>,
    /// ...and above this floor (default `1.5e-3 max(lambda)` for `"tracking"`, 0 else).
    pub floor: Option<f64>,
    /// Baseline time constant, s (default 1).
    pub baseline_time: Option<f64>,
    /// Time constant of the reference estimate of `"reference-residual"`, s (default 1).
    pub reference_time: Option<f64>,
    /// `"reference-residual"`: a joint's row is left out while its speed is below this,
    /// rad/s or m/s (default 0.05; 0: never)...
    pub reversal_speed: Option<f64>,
    /// ...and for this long after, s (default 0.1).
    pub reversal_hold: Option<f64>,
    /// Minimum time in adaptive mode before detection is armed, s (default 1).
    pub dwell: Option<f64>,
    /// `Lambda` of the tracking residual (default: the adaptive law's `lambda`).
    pub lambda: Option<Vec<f64>>,
}

/// Switch back (PD -> adaptive).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SwitchBackSpec {
    /// `"ultimate-bound"` (sound, default), `"thesis"` (Eq. 5.34 as written) or `"none"`.
    pub criterion: Option<String>,
    /// Minimum time in PD mode, s (default 2).
    pub dwell: Option<f64>,
    /// Stationarity window, s (default 1).
    pub window: Option<f64>,
    /// Largest movement of each parameter over the window (default kg 0.3, kg m 0.1,
    /// kg m^2 0.5, friction 2 N m or N m s/rad).
    pub tolerance: Option<GainSpec>,
    /// Mean prediction error at most this many times its quiet level (default 3; "inf" to
    /// ignore the residual).
    pub residual_factor: Option<f64>,
    /// Check period, s (default 0.01).
    pub check_period: Option<f64>,
    /// The conditions must hold this long, s (default 0.1).
    pub hold: Option<f64>,
    /// Disturbance torque bound per joint, N m (default 0).
    pub disturbance_bound: Option<Vec<f64>>,
    /// Ultimate bound: largest predicted servo error, rad (default 0.05).
    pub servo_tolerance: Option<f64>,
    /// Ultimate bound: the mismatch torque at this many standard deviations of the
    /// estimate (default 2).
    pub confidence: Option<f64>,
    /// Thesis: switch when `Vdot <= vdot_max` (default 0).
    pub vdot_max: Option<f64>,
    /// Thesis: `P_A`, `P_B` (default: the adaptive law's, or 1 and 0.01).
    pub p_a: Option<Vec<f64>>,
    pub p_b: Option<Vec<f64>>,
}

/// The identification phase: adaptation gain x `gain_scale` for `duration` s.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IdentificationSpec {
    pub duration: f64,
    pub gain_scale: f64,
}

/// A gain per estimated parameter: one number for all, a list (in the order of the
/// parameter names), or one number per kind of parameter.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum GainSpec {
    Scalar(f64),
    List(Vec<f64>),
    ByUnit(GainByUnit),
}

/// Gains by the unit of the parameter (mass kg, first moments kg m, second moments kg m^2,
/// friction coefficients).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GainByUnit {
    pub kg: f64,
    pub kg_m: f64,
    pub kg_m2: f64,
    #[serde(default)]
    pub friction: Option<f64>,
}

/// A priori bounds on one estimated parameter (named as in `sacm model show`'s list:
/// `body.m`, `body.mc_x`, ..., `joint.coulomb`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoundSpec {
    pub param: String,
    pub lower: f64,
    pub upper: f64,
}

/// The adaptive controller: the law and its gains. Fields a law does not use are ignored
/// (so `--set controller.law=...` switches laws on one scenario); the resolved scenario
/// spells out every default.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveSpec {
    /// `"thesis"` (Eq. 4.77), `"craig-hsu-sastry"`, `"slotine-li"` or `"composite"`.
    #[serde(default = "default_law")]
    pub law: String,
    /// Servo natural frequencies (computed-torque laws) or `Lambda` (Slotine-Li), rad/s.
    pub lambda: Vec<f64>,
    /// Thesis: diagonals of `P_A`, `P_B` (default 1 and 0.01).
    #[serde(default)]
    pub p_a: Option<Vec<f64>>,
    #[serde(default)]
    pub p_b: Option<Vec<f64>>,
    /// Craig-Hsu-Sastry: `psi` (default `lambda / 2`, must be `< 2 lambda`).
    #[serde(default)]
    pub psi: Option<Vec<f64>>,
    /// Slotine-Li / composite: `K_D` (default `2 lambda_i H_ii(q0)` of the controller's model).
    #[serde(default)]
    pub kd: Option<Vec<f64>>,
    /// Adaptation gain (composite: the initial least-squares gain `P(0)`).
    pub gamma: GainSpec,
    /// `"measured"` (needs `sensors.acceleration = true`) or `"filtered"`.
    #[serde(default = "default_acceleration")]
    pub acceleration: String,
    /// Bandwidth of the velocity filter that gives the acceleration, Hz.
    #[serde(default)]
    pub acceleration_filter_hz: Option<f64>,
    /// Model and adaptation every this many servo periods.
    #[serde(default = "one")]
    pub adapt_every: usize,
    #[serde(default = "default_estimate")]
    pub estimate: EstimateSpec,
    /// `"none"`, `"viscous"`, `"coulomb"` or `"viscous+coulomb"` columns.
    #[serde(default = "default_friction_none")]
    pub friction: String,
    /// `"project"`, `"reset"` (the thesis) or `"none"`.
    #[serde(default = "default_bounds_mode")]
    pub bounds_mode: String,
    #[serde(default)]
    pub bounds: Vec<BoundSpec>,
    /// Composite adaptation's prediction-error part.
    #[serde(default)]
    pub composite: Option<CompositeSpec>,
    #[serde(default)]
    pub model: ControllerModelSpec,
}

/// Composite adaptation: weight of the prediction error and the torque estimator's filter
/// and forgetting.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CompositeSpec {
    #[serde(default = "default_weight")]
    pub weight: f64,
    #[serde(default = "default_filter_hz")]
    pub filter_hz: f64,
    #[serde(default = "default_forgetting")]
    pub forgetting: String,
    #[serde(default = "default_lambda0")]
    pub lambda0: f64,
    /// Gain bound (default `10 ||P(0)||`).
    #[serde(default)]
    pub k0: Option<f64>,
}

impl Default for CompositeSpec {
    fn default() -> Self {
        Self {
            weight: default_weight(),
            filter_hz: default_filter_hz(),
            forgetting: default_forgetting(),
            lambda0: default_lambda0(),
            k0: None,
        }
    }
}

/// An on-line least-squares estimator (Chapter 5).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSpec {
    /// `"torque"` (filtered torque regressor, n equations per sample; the default: it
    /// identifies faster and with less bias, see docs/ADAPTATION.md) or `"energy"` (the
    /// thesis's, one power equation per sample).
    #[serde(default = "default_estimator_kind")]
    pub kind: String,
    /// Energy estimator: `"increments"` (exact) or `"thesis"` (as written).
    #[serde(default = "default_discretisation")]
    pub discretisation: String,
    /// Bandwidth of the filter `1 / (s + lambda_f)`, `lambda_f = 2 pi filter_hz`.
    #[serde(default = "default_filter_hz")]
    pub filter_hz: f64,
    /// `Gamma(0)`: one number (times the identity) or per parameter.
    pub gamma0: GainSpec,
    /// `"bounded-gain"` (Eq. 5.38), `"exponential"` or `"none"`.
    #[serde(default = "default_forgetting")]
    pub forgetting: String,
    /// Forgetting rate, 1/s.
    #[serde(default = "default_lambda0")]
    pub lambda0: f64,
    /// Gain bound `k0` (default `100 ||Gamma(0)||_F`).
    #[serde(default)]
    pub k0: Option<f64>,
    #[serde(default = "default_estimate")]
    pub estimate: EstimateSpec,
    /// Friction columns: `"none"` (the thesis), `"viscous"`, `"coulomb"`, `"viscous+coulomb"`.
    #[serde(default = "default_friction_estimator")]
    pub friction: String,
    #[serde(default = "default_bounds_mode")]
    pub bounds_mode: String,
    #[serde(default)]
    pub bounds: Vec<BoundSpec>,
    /// The a priori model the estimator starts from (default: the controller's).
    #[serde(default)]
    pub model: ControllerModelSpec,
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

/// Built-in scenarios: name, one line, TOML text.
pub const BUILTIN_SCENARIOS: [(&str, &str, &str); 20] = [
    (
        "switching-cycle",
        "the full switching cycle of Figure 3.2: PD -> adaptive, grasp 15 -> 25 kg, back to PD and to adaptive, then a drop",
        include_str!("../scenarios/switching-cycle.toml"),
    ),
    (
        "switching-cycle-puma",
        "the switching cycle on the PUMA 560: 3 kg payload, drop to 0.5 kg at t = 8 s, grasp 3 kg at t = 16 s",
        include_str!("../scenarios/switching-cycle-puma.toml"),
    ),
    (
        "ct-tracking",
        "thesis arm (set 4.79) tracking Eq. 4.80 under computed torque with the exact model",
        include_str!("../scenarios/ct-tracking.toml"),
    ),
    (
        "ct-payload-drop",
        "the same after the payload drops 10 -> 5 kg at t = 1 s, the model left at 10 kg (the failure of Figure 3.1)",
        include_str!("../scenarios/ct-payload-drop.toml"),
    ),
    (
        "pd-regulation",
        "PD (Eq. 5.23) with gravity compensation regulating the thesis arm to a set point",
        include_str!("../scenarios/pd-regulation.toml"),
    ),
    (
        "adaptive-tracking-small",
        "thesis law tracking through a small payload drop 10 -> 7.5 kg at t = 1 s (Section 4.6.2, Figures 4.9-4.10)",
        include_str!("../scenarios/adaptive-tracking-small.toml"),
    ),
    (
        "adaptive-tracking-medium",
        "thesis law tracking through a medium payload drop 10 -> 5 kg at t = 1 s (Section 4.6.2, Figures 4.7-4.8)",
        include_str!("../scenarios/adaptive-tracking-medium.toml"),
    ),
    (
        "adaptive-tracking-large",
        "thesis law tracking through a large payload drop 10 -> 2.5 kg at t = 1 s (Section 4.6.2, Figures 4.11-4.12)",
        include_str!("../scenarios/adaptive-tracking-large.toml"),
    ),
    (
        "adaptive-identification-small",
        "thesis law identifying a small step 5 -> 3.75 kg at t = 2 s (Section 4.6.3.1, Figures 4.15-4.16)",
        include_str!("../scenarios/adaptive-identification-small.toml"),
    ),
    (
        "adaptive-identification-medium",
        "thesis law identifying a medium step 10 -> 5 kg at t = 2 s (Section 4.6.3.1, Figures 4.13-4.14)",
        include_str!("../scenarios/adaptive-identification-medium.toml"),
    ),
    (
        "adaptive-identification-large",
        "thesis law identifying a large step 5 -> 10 kg at t = 2 s (Section 4.6.3.1, Figures 4.17-4.18)",
        include_str!("../scenarios/adaptive-identification-large.toml"),
    ),
    (
        "adaptive-disturbance-small",
        "thesis law identifying 10 -> 5 kg with a small (1 %) disturbance (Section 4.6.3.2, Figures 4.19-4.20)",
        include_str!("../scenarios/adaptive-disturbance-small.toml"),
    ),
    (
        "adaptive-disturbance-large",
        "thesis law identifying 10 -> 5 kg with a large (50 %) disturbance (Section 4.6.3.2, Figures 4.21-4.22)",
        include_str!("../scenarios/adaptive-disturbance-large.toml"),
    ),
    (
        "adaptive-no-prior",
        "thesis law identifying every parameter with no a priori knowledge (Section 4.6.4, Figures 4.23-4.24)",
        include_str!("../scenarios/adaptive-no-prior.toml"),
    ),
    (
        "adaptive-no-prior-disturbance",
        "the same with a 50 % disturbance (Section 4.6.4, Figures 4.25-4.26)",
        include_str!("../scenarios/adaptive-no-prior-disturbance.toml"),
    ),
    (
        "adaptive-set-4.81",
        "thesis law on the larger arm of set 4.81, 15 -> 7 kg at t = 2 s (Section 4.6.5, Figures 4.27-4.28)",
        include_str!("../scenarios/adaptive-set-4.81.toml"),
    ),
    (
        "pd-ls-large",
        "PD + thesis estimator after a large change, 15 -> 25 kg (Section 5.7.2, Figures 5.2-5.4)",
        include_str!("../scenarios/pd-ls-large.toml"),
    ),
    (
        "pd-ls-very-large",
        "PD + thesis estimator after a very large change, 15 -> 30 kg from an 18 kg estimate (Section 5.7.3, Figures 5.5-5.7)",
        include_str!("../scenarios/pd-ls-very-large.toml"),
    ),
    (
        "pd-ls-disturbance-medium",
        "PD + thesis estimator, 15 -> 25 kg with a 25 % disturbance (Section 5.7.4.2, Figures 5.8-5.10)",
        include_str!("../scenarios/pd-ls-disturbance-medium.toml"),
    ),
    (
        "pd-ls-disturbance-large",
        "PD + thesis estimator, 15 -> 25 kg with a 50 % disturbance (Section 5.7.4.3, Figures 5.11-5.13)",
        include_str!("../scenarios/pd-ls-disturbance-large.toml"),
    ),
];

/// The default of `sacm run`.
pub const DEFAULT_SCENARIO: &str = "switching-cycle";
/// The reference scenario of the simulator's speed (`sacm bench sim` and the criterion bench
/// `sim`): the thesis arm under computed torque, 1 kHz control, RK4 at 1 kHz.
pub const SIM_BENCH_SCENARIO: &str = "ct-tracking";

/// Parses scenario TOML (errors carry line and column), then applies `--set key.path=value`
/// overrides.
pub fn parse_scenario(text: &str, origin: &str, sets: &[String]) -> Result<Scenario, LoadError> {
    let terr = |message: String| LoadError::Toml {
        path: origin.into(),
        message,
    };
    let direct: Scenario = toml::from_str(text).map_err(|e| terr(e.to_string()))?;
    if sets.is_empty() {
        return Ok(direct);
    }
    let mut value: toml::Table = toml::from_str(text).map_err(|e| terr(e.to_string()))?;
    for s in sets {
        let (path, raw) = s.split_once('=').ok_or_else(|| LoadError::Field {
            field: "--set".into(),
            value: s.clone(),
            expected: "key.path=value, e.g. controller.lambda=[12, 12, 12]".into(),
        })?;
        let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            Ok(mut t) => t.remove("v").expect("key v"),
            Err(_) => toml::Value::String(raw.to_string()),
        };
        let keys: Vec<&str> = path.trim().split('.').collect();
        let mut table = &mut value;
        for (k, key) in keys.iter().enumerate() {
            if k + 1 == keys.len() {
                table.insert(key.to_string(), parsed.clone());
            } else {
                let entry = table
                    .entry(key.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                table = entry.as_table_mut().ok_or_else(|| LoadError::Field {
                    field: format!("--set {path}"),
                    value: key.to_string(),
                    expected: "a path through tables (this key holds a value)".into(),
                })?;
            }
        }
    }
    let text2 = toml::to_string(&value).map_err(|e| terr(e.to_string()))?;
    toml::from_str(&text2).map_err(|e| terr(format!("after --set: {e}")))
}

/// Loads a scenario from a `.toml` path or a built-in name.
pub fn load_scenario(spec: &str, sets: &[String]) -> Result<Scenario, LoadError> {
    if spec.to_ascii_lowercase().ends_with(".toml") {
        let text = std::fs::read_to_string(spec).map_err(|e| LoadError::Io {
            path: spec.into(),
            source: e,
        })?;
        return parse_scenario(&text, spec, sets);
    }
    if let Some((e, variant)) = crate::thesis_experiments::find(spec) {
        // A thesis experiment: its built-in with the experiment's and the variant's settings
        // (then the caller's), named after the experiment.
        let mut all = e.sets(variant, &[]);
        all.push(format!("name=\"{}-{}\"", e.id, variant.name()));
        all.extend(sets.iter().cloned());
        return load_scenario(e.scenario, &all);
    }
    match BUILTIN_SCENARIOS.iter().find(|b| b.0 == spec) {
        Some(b) => parse_scenario(b.2, &format!("built-in scenario '{}'", b.0), sets),
        None => Err(LoadError::Field {
            field: "scenario".into(),
            value: format!("'{spec}'"),
            expected: format!(
                "a .toml file, a built-in ({}) or a thesis experiment ({}, each also as ID/faithful)",
                BUILTIN_SCENARIOS
                    .iter()
                    .map(|b| b.0)
                    .collect::<Vec<_>>()
                    .join(", "),
                crate::thesis_experiments::THESIS_EXPERIMENTS
                    .iter()
                    .map(|e| e.id)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}
