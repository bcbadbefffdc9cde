//! The thesis's experiments (Sections 4.6 and 5.7, the switching cycle of Figure 3.2 and
//! the robustness runs beyond the thesis), named after their sections: each is a built-in
//! scenario plus the settings that make it this experiment, and the settings of its two
//! variants. `faithful` runs the thesis's algorithms as written, `default` ours; the two share
//! the trajectory, disturbance seed, torque limits and rates. `sacm run 4.6.2-small` runs the
//! default variant, `sacm run 4.6.2-small/faithful` the other; `sacm list` names them all.

/// One experiment.
#[derive(Clone, Copy, Debug)]
pub struct ThesisExperiment {
    pub section: &'static str,
    pub id: &'static str,
    /// The built-in scenario it starts from.
    pub scenario: &'static str,
    /// Settings of both variants (on top of the built-in).
    pub both: &'static [&'static str],
    pub faithful: &'static [&'static str],
    pub default: &'static [&'static str],
}

/// The two ways an experiment runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Faithful,
    Default,
}

impl Variant {
    pub fn name(self) -> &'static str {
        match self {
            Variant::Faithful => "faithful",
            Variant::Default => "default",
        }
    }
}

impl ThesisExperiment {
    /// The `--set` settings of `variant`, then `extra`.
    pub fn sets(&self, variant: Variant, extra: &[String]) -> Vec<String> {
        let v = match variant {
            Variant::Faithful => self.faithful,
            Variant::Default => self.default,
        };
        self.both
            .iter()
            .chain(v)
            .map(|s| s.to_string())
            .chain(extra.iter().cloned())
            .collect()
    }
}

/// `ID` or `ID/faithful` or `ID/default`.
pub fn find(spec: &str) -> Option<(&'static ThesisExperiment, Variant)> {
    let (id, variant) = match spec.rsplit_once('/') {
        Some((id, "faithful")) => (id, Variant::Faithful),
        Some((id, "default")) => (id, Variant::Default),
        Some(_) => return None,
        None => (spec, Variant::Default),
    };
    THESIS_EXPERIMENTS
        .iter()
        .find(|e| e.id == id)
        .map(|e| (e, variant))
}

/// Our defaults for the adaptive runs of Chapter 4: composite adaptation.
pub const ADAPTIVE_DEFAULT: &[&str] = &["controller.law=\"composite\""];
/// Our defaults for the PD-mode runs of Chapter 5: the torque estimator, Coulomb columns,
/// exact increments.
pub const PD_DEFAULT: &[&str] = &[
    "controller.estimator.kind=\"torque\"",
    "controller.estimator.friction=\"coulomb\"",
    "controller.estimator.discretisation=\"increments\"",
];
/// The thesis's algorithms in the supervisor: its adaptive law, its energy estimator as
/// written (every row taken: no innovation gate), Eq. 5.34, and the switch back once each
/// estimate has converged (the parameter test). The thesis gives its monitor no window: the
/// 50 ms one its figures were measured with is kept (the default's is derived from the
/// rows' filter, docs/SUPERVISOR.md; on the thesis's single energy row it raises false alarms).
pub const CYCLE_FAITHFUL: &[&str] = &[
    "controller.adaptive.law=\"thesis\"",
    "controller.switch_back.criterion=\"thesis\"",
    "controller.switch_back.stationarity=\"parameters\"",
    "controller.detection.window=0.05",
    "controller.estimator.kind=\"energy\"",
    "controller.estimator.discretisation=\"thesis\"",
    "controller.estimator.friction=\"none\"",
    "controller.estimator.gate.enabled=false",
];
/// The thesis's estimator of Chapter 5 as written: every row taken (no innovation gate).
pub const PD_FAITHFUL: &[&str] = &["controller.estimator.gate.enabled=false"];

pub const THESIS_EXPERIMENTS: &[ThesisExperiment] = &[
    ThesisExperiment {
        section: "4.6.2",
        id: "4.6.2-small",
        scenario: "adaptive-tracking-small",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.2",
        id: "4.6.2-medium",
        scenario: "adaptive-tracking-medium",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.2",
        id: "4.6.2-large",
        scenario: "adaptive-tracking-large",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.1",
        id: "4.6.3.1-small",
        scenario: "adaptive-identification-small",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.1",
        id: "4.6.3.1-medium",
        scenario: "adaptive-identification-medium",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.1",
        id: "4.6.3.1-large",
        scenario: "adaptive-identification-large",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.2",
        id: "4.6.3.2-1pct",
        scenario: "adaptive-disturbance-small",
        both: &["disturbance.amplitude_percent=1"],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.2",
        id: "4.6.3.2-5pct",
        scenario: "adaptive-disturbance-small",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.2",
        id: "4.6.3.2-50pct",
        scenario: "adaptive-disturbance-large",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.3.2",
        id: "4.6.3.2-200pct",
        scenario: "adaptive-disturbance-large",
        both: &["disturbance.amplitude_percent=200"],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.4",
        id: "4.6.4",
        scenario: "adaptive-no-prior",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "4.6.5",
        id: "4.6.5",
        scenario: "adaptive-set-4.81",
        both: &[],
        faithful: &[],
        default: ADAPTIVE_DEFAULT,
    },
    ThesisExperiment {
        section: "5.7.2",
        id: "5.7.2",
        scenario: "pd-ls-large",
        both: &[],
        faithful: PD_FAITHFUL,
        default: PD_DEFAULT,
    },
    ThesisExperiment {
        section: "5.7.2",
        id: "5.7.2-torque-limits",
        scenario: "pd-ls-large",
        both: &["actuators.torque_limit=[1200.0, 800.0, 150.0]"],
        faithful: PD_FAITHFUL,
        default: PD_DEFAULT,
    },
    ThesisExperiment {
        section: "5.7.3",
        id: "5.7.3",
        scenario: "pd-ls-very-large",
        both: &[],
        faithful: PD_FAITHFUL,
        default: PD_DEFAULT,
    },
    ThesisExperiment {
        section: "5.7.4",
        id: "5.7.4-5pct",
        scenario: "pd-ls-large",
        both: &[],
        faithful: PD_FAITHFUL,
        default: PD_DEFAULT,
    },
    ThesisExperiment {
        section: "5.7.4",
        id: "5.7.4-25pct",
        scenario: "pd-ls-disturbance-medium",
        both: &[],
        faithful: PD_FAITHFUL,
        default: PD_DEFAULT,
    },
    ThesisExperiment {
        section: "5.7.4",
        id: "5.7.4-50pct",
        scenario: "pd-ls-disturbance-large",
        both: &[],
        faithful: PD_FAITHFUL,
        default: PD_DEFAULT,
    },
    ThesisExperiment {
        section: "3.5 / Figure 3.2",
        id: "cycle",
        scenario: "switching-cycle",
        both: &[],
        faithful: CYCLE_FAITHFUL,
        default: &[],
    },
    ThesisExperiment {
        section: "beyond the thesis: 200 % disturbance",
        id: "cycle-200pct",
        scenario: "switching-cycle",
        both: &[
            "disturbance.amplitude_percent=200",
            "controller.switch_back.disturbance_bound=[1200.0, 800.0, 120.0]",
        ],
        faithful: CYCLE_FAITHFUL,
        default: &[],
    },
    ThesisExperiment {
        section: "beyond the thesis: PUMA 560",
        id: "cycle-puma",
        scenario: "switching-cycle-puma",
        both: &[],
        faithful: CYCLE_FAITHFUL,
        default: &[],
    },
];
