//! Scenario files (TOML): everything a run needs, with unknown keys rejected (with line and
//! column) and every default spelled out in the resolved form written next to the results.
//!
//! The parts: [`Scenario`] and the re-exported controller configurations here, the other
//! tables in `schema`, the built-in scenarios in `builtins`, parsing, `--set` overlays and
//! loading in `parse`.

mod builtins;
mod parse;
mod schema;

use serde::{Deserialize, Serialize};

pub use builtins::{BUILTIN_SCENARIOS, DEFAULT_SCENARIO, SIM_BENCH_SCENARIO};
pub use parse::{load_scenario, parse_scenario};
pub use schema::{
    AutoWord, CsvChoice, EventSpec, InitialSpec, KernelChoice, LockSpec, MetricsSpec, ModelSpec,
    OutputSpec, TrajectorySpec, CSV_AUTO_VALUES,
};

/// The simulated loop's tables: the core's configurations (`sacm_core::config`), laid over
/// their defaults.
pub use sacm_core::config::{
    ActuatorSpec, DisturbanceSpec, FaultChoice, FaultSpec, GuardSpec, IntegratorChoice, JointRef,
    LimitsSpec, PlantSpec, PulseSpec, RatesSpec, SensorChoice, SensorSpec,
};

/// The controller part of a scenario: the core's configurations, each field optional in
/// a file and laid over the core's defaults (`sacm_core::config`).
pub use sacm_core::config::{
    AccelerationChoice, AdaptiveSpec, BoundSpec, CompositeSpec, ComputedTorqueSpec,
    ControllerModelSpec, ControllerSpec, CriterionKind, DetectionSpec, EstimateSpec, EstimatorKind,
    EstimatorSpec, ForgettingKind, FrictionChoice, GainByUnit, GainSpec, IdentificationSpec,
    LawKind, OpenLoopSpec, PayloadSpec, PdControllerSpec, PdSpec, SupervisorSpec, SwitchBackSpec,
};

fn default_seed() -> u64 {
    1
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
    /// Default: the arm's exciting harmonic trajectory, every field derived.
    #[serde(default)]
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
    /// Injected sensor and actuator faults (docs/FAULTS.md). Default none.
    #[serde(default, rename = "fault", skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
    /// The measurement guard every feedback controller runs behind (docs/FAULTS.md).
    #[serde(default)]
    pub guard: GuardSpec,
    #[serde(default)]
    pub metrics: MetricsSpec,
    #[serde(default)]
    pub limits: LimitsSpec,
    #[serde(default)]
    pub output: OutputSpec,
}
