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
    #[serde(deserialize_with = "crate::controller_toml::deserialize")]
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

/// The controller part of a scenario: the core's configurations, each field optional in
/// a file and laid over the core's defaults (`sacm_core::config`).
pub use sacm_core::config::{
    AccelerationChoice, AdaptiveSpec, BoundSpec, CompositeSpec, ComputedTorqueSpec,
    ControllerModelSpec, ControllerSpec, CriterionKind, DetectionSpec, EstimateSpec, EstimatorKind,
    EstimatorSpec, ForgettingKind, FrictionChoice, GainByUnit, GainSpec, IdentificationSpec,
    LawKind, PayloadSpec, PdControllerSpec, PdSpec, SupervisorSpec, SwitchBackSpec,
};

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
