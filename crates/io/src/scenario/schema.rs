//! The tables of a scenario file that are not the core's configurations (those, re-exported
//! by the parent module, are `[controller]`, plant, rates, sensors, actuators, disturbance
//! and limits): model, trajectory, initial state, events, metrics and output.

use serde::{Deserialize, Serialize};

fn yes() -> bool {
    true
}

fn payload_name() -> String {
    "payload".into()
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    pub name: String,
    /// URDF joints locked at positions.
    #[serde(default)]
    pub lock: Vec<LockSpec>,
    /// URDF link whose frame is the tip (the tip path, the payload's link). Default: the
    /// deepest leaf link of the URDF, first in file order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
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

/// The desired motion.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// Eq. 4.80. What is left out is the default exciting trajectory of the arm
    /// (`sacm_core::config::exciting_harmonic`: `A` the centre of each joint's range, `B`
    /// within half of each limit, `phi_i = pi i / n`, `omega` from the servo bandwidth);
    /// `multipliers` default to the thesis's `(10, 8), (6, 4), (2, 1)`, cycled over the
    /// joints. The resolved scenario spells out the values used.
    Harmonic {
        #[serde(rename = "A", default)]
        a: Vec<f64>,
        #[serde(rename = "B", default)]
        b: Vec<f64>,
        #[serde(default)]
        phi: Vec<f64>,
        #[serde(default)]
        omega: Option<f64>,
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

impl Default for TrajectorySpec {
    /// The arm's default exciting trajectory (every harmonic field derived).
    fn default() -> Self {
        TrajectorySpec::Harmonic {
            a: Vec::new(),
            b: Vec::new(),
            phi: Vec::new(),
            omega: None,
            multipliers: None,
        }
    }
}

/// Initial state relative to the reference: `q(0) = q_d(0) - error`, `qd(0) = qd_d(0)`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    pub error: Option<Vec<f64>>,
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
    /// Attach a point-mass payload at `position` in a body's frame. Left out: `mass` the
    /// payload the arm is sized for (`sacm_core::config::payload_scale`), `body` the tip link
    /// (the tip frame's body), `position` the tip frame's offset in it, `name` "payload".
    Attach {
        t: f64,
        #[serde(default = "payload_name")]
        name: String,
        #[serde(default)]
        mass: Option<f64>,
        #[serde(default)]
        position: Option<[f64; 3]>,
        #[serde(default)]
        body: Option<String>,
    },
    /// Detach the payload `name` (default "payload").
    Detach {
        t: f64,
        #[serde(default = "payload_name")]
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
    /// How long after an injected fault ends its outcome is read, s (the summary's
    /// `faults`).
    pub fault_window: f64,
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
            fault_window: d.fault_window,
        }
    }
}

/// `output.csv`: `true`, `false`, or `"auto"` (the default): written while the time series
/// has at most [`CSV_AUTO_VALUES`] values.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum CsvChoice {
    Always(bool),
    Auto(AutoWord),
}

/// The word `"auto"`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum AutoWord {
    Auto,
}

/// The largest time series `output.csv = "auto"` writes as CSV: 2 million values (about
/// 32 MB of text; the 24-s switching cycle has 1.6 million). Larger runs get the Parquet
/// file (zstd, a third of the CSV's size or less) unless `output.csv = true`.
pub const CSV_AUTO_VALUES: usize = 2_000_000;

impl CsvChoice {
    /// The rule the run's folder applies (`sacm_report::RunDirStream`).
    pub fn rule(self) -> sacm_report::CsvRule {
        match self {
            CsvChoice::Always(true) => sacm_report::CsvRule::Always,
            CsvChoice::Always(false) => sacm_report::CsvRule::Never,
            CsvChoice::Auto(_) => sacm_report::CsvRule::UpTo(CSV_AUTO_VALUES as u64),
        }
    }
    /// Whether a series of `values` values is written as CSV.
    pub fn writes(self, values: usize) -> bool {
        self.rule().writes(values as u64)
    }
}

impl Default for CsvChoice {
    fn default() -> Self {
        CsvChoice::Auto(AutoWord::Auto)
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    #[serde(default)]
    pub csv: CsvChoice,
    #[serde(default = "yes")]
    pub parquet: bool,
    #[serde(default = "yes")]
    pub plots: bool,
    /// Every k-th control instant goes to the time-series files (`timeseries.*`,
    /// `log.parquet`; default 1: every instant). The metrics and the figures see every
    /// instant whatever k is.
    #[serde(default = "one")]
    pub record_every: usize,
}

fn one() -> usize {
    1
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            csv: CsvChoice::default(),
            parquet: true,
            plots: true,
            record_every: 1,
        }
    }
}
