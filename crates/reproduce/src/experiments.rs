//! The reproduced experiments: each a thesis experiment id, the figures it reports, the plot
//! to link, and why a default run does not beat a figure.

use sacm_io::thesis_experiments::{find, ThesisExperiment};

use crate::quantities::Q;

/// One experiment: a built-in, settings for both variants, and what the thesis reports.
pub(crate) struct Exp {
    /// A [`THESIS_EXPERIMENTS`](sacm_io::thesis_experiments::THESIS_EXPERIMENTS) id.
    pub id: &'static str,
    pub figures: &'static [(Q, Option<f64>)],
    pub plot: &'static str,
    pub quick: bool,
}

impl Exp {
    pub(crate) fn def(&self) -> &'static ThesisExperiment {
        find(self.id)
            .expect("every reproduced experiment is defined")
            .0
    }
}

/// Why the default run does not beat the thesis's figure, as far as we know (the measured
/// evidence is in docs/REPRODUCTION_NOTES.md); written into the report for every row marked
/// "no".
pub(crate) fn why_not(id: &str, q: Q) -> &'static str {
    match (id, q) {
        (id, Q::MaxDeviation) if id.starts_with("4.6.2") => {
            "the servo bandwidth, which the thesis does not state: every law runs at \
             lambda = 10 rad/s here, and the deviation falls about as lambda^-1.6 (measured); near \
             80-100 rad/s composite adaptation beats the small and medium drops, the large one \
             needs adaptation gains rescaled with lambda"
        }
        (id, Q::IdTime) if id.starts_with("4.6.3.1") => {
            "the excitation: the path at omega = 8 rad/s, with amplitudes small enough for \
             finite torques, barely excites link 3's seven base parameters; 10x and 100x \
             adaptation gains did not shorten it, and without the disturbance the mass does not \
             settle at all"
        }
        ("4.6.4", Q::IdTime | Q::RelError) => {
            "the excitation again: every body's base parameters are estimated, from a model with \
             every inertial parameter halved, on the omega = 5 rad/s path with no disturbance to \
             add excitation, at the adaptation gains of 4.6.3; the path determines the mass so \
             weakly that a change of at most 1 ulp in every sine and cosine (sacm's sin_cos for \
             the C library's) moved its steady-state error from 4.99 % to 5.17 %, across the 5 % \
             band of the identification time"
        }
        ("4.6.3.2-5pct", Q::MassRange) => {
            "the window: the range here is over the last 2 s; the thesis's plotted window is not \
             stated"
        }
        (id, Q::TipRms | Q::SteadyTip) if id.starts_with("5.7.2") => {
            "the PD regulator has no feed-forward, so its error is of order H qdd_d / kp plus \
             the old payload's gravity error over kp: the thesis's 0.015 mm needs gains about \
             700 times its Chapter 5 gains; at the stated torque limits the regulator saturates"
        }
        _ => "not analysed yet",
    }
}

pub(crate) const EXPERIMENTS: &[Exp] = &[
    Exp {
        id: "4.6.2-small",
        figures: &[(Q::MaxDeviation, Some(0.58))],
        plot: "tip_path_error",
        quick: false,
    },
    Exp {
        id: "4.6.2-medium",
        figures: &[(Q::MaxDeviation, Some(2.31))],
        plot: "tip_path_error",
        quick: true,
    },
    Exp {
        id: "4.6.2-large",
        figures: &[(Q::MaxDeviation, Some(3.73))],
        plot: "tip_path_error",
        quick: false,
    },
    Exp {
        id: "4.6.3.1-small",
        figures: &[(Q::IdTime, Some(0.3))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.3.1-medium",
        figures: &[(Q::IdTime, Some(0.3))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.3.1-large",
        figures: &[(Q::IdTime, Some(1.0))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.3.2-1pct",
        figures: &[(Q::MassRange, None)],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.3.2-5pct",
        figures: &[(Q::MassRange, Some(0.23))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.3.2-50pct",
        figures: &[(Q::MassRange, Some(18.8))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.3.2-200pct",
        figures: &[(Q::Bounded, Some(0.0)), (Q::TipRms, None)],
        plot: "tip_path_error",
        quick: false,
    },
    Exp {
        id: "4.6.4",
        figures: &[(Q::IdTime, Some(6.5)), (Q::RelError, Some(3.0))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "4.6.5",
        figures: &[(Q::TipRms, None), (Q::IdTime, None)],
        plot: "tip_path_error",
        quick: false,
    },
    Exp {
        id: "5.7.2",
        figures: &[
            (Q::IdTime, Some(2.54)),
            (Q::SteadyError, Some(0.68)),
            (Q::SteadyTip, Some(0.015)),
        ],
        plot: "estimates",
        quick: true,
    },
    Exp {
        id: "5.7.2-torque-limits",
        figures: &[(Q::SteadyTip, Some(0.015)), (Q::SteadyError, Some(0.68))],
        plot: "tip_path_error",
        quick: false,
    },
    Exp {
        id: "5.7.3",
        figures: &[(Q::IdTime, Some(2.67)), (Q::SteadyError, Some(1.2))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "5.7.4-5pct",
        figures: &[(Q::SteadyError, None)],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "5.7.4-25pct",
        figures: &[(Q::SteadyError, Some(1.4))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "5.7.4-50pct",
        figures: &[(Q::SteadyError, Some(2.7))],
        plot: "estimates",
        quick: false,
    },
    Exp {
        id: "cycle",
        figures: &[
            (Q::Detection(0), None),
            (Q::Back(0), None),
            (Q::Detection(1), None),
            (Q::Back(1), None),
            (Q::FalseAlarms, None),
            (Q::TipRms, None),
        ],
        plot: "mode_timeline",
        quick: true,
    },
    Exp {
        id: "cycle-200pct",
        figures: &[(Q::Bounded, None), (Q::TipRms, None)],
        plot: "mode_timeline",
        quick: false,
    },
    Exp {
        id: "cycle-puma",
        figures: &[
            (Q::Detection(0), None),
            (Q::Back(0), None),
            (Q::Detection(1), None),
            (Q::Back(1), None),
            (Q::FalseAlarms, None),
            (Q::TipRms, None),
        ],
        plot: "mode_timeline",
        quick: false,
    },
];
