//! `sacm reproduce`: every experiment of Sections 4.6 and 5.7 and the switching cycle, each
//! with the thesis's algorithms as written ("faithful") and with our defaults ("default"),
//! on the same trajectory, disturbance seed, torque limits and rates. Writes
//! `reproduction.json` (one row per reported figure) and `REPRODUCTION.md`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use sacm_core::sim::metrics::{summarize, Summary};
use sacm_core::sim::RunOutput;
use sacm_io::resolve::resolve;
use sacm_io::scenario::load_scenario;
use sacm_io::thesis_experiments::{find, ThesisExperiment};
use serde_json::{json, Value};

use crate::CliError;

#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "out/reproduce")]
    pub out: String,
    /// The reduced form (CI): one experiment per group and no plots.
    #[arg(long)]
    pub quick: bool,
}

/// What is read off a run.
#[derive(Clone, Copy)]
enum Q {
    /// Largest tip-path deviation after the first event, mm.
    MaxDeviation,
    /// Identification time of `link3.m` after its last change, s.
    IdTime,
    /// Steady-state error of the mass estimate, kg (absolute mean).
    SteadyError,
    /// Steady-state error of the mass estimate, % of the truth.
    RelError,
    /// Range (max - min) of the mass estimate over the last 2 s, kg.
    MassRange,
    /// 1 when the run reached its horizon bounded, else 0.
    Bounded,
    /// Tip-path error, RMS over the run, mm.
    TipRms,
    /// Detection delay of the k-th change, ms.
    Detection(usize),
    /// From the k-th change back to adaptive mode, s.
    Back(usize),
    /// Switches to PD without a change.
    FalseAlarms,
    /// Mean tip-path error over the steady-state window, mm.
    SteadyTip,
}

impl Q {
    fn name(self) -> String {
        match self {
            Q::MaxDeviation => "max tip-path deviation after the change".into(),
            Q::IdTime => "identification time of the mass".into(),
            Q::SteadyError => "steady-state mass error |mean|".into(),
            Q::RelError => "steady-state mass error".into(),
            Q::MassRange => "mass estimate range over the last 2 s".into(),
            Q::Bounded => "bounded to the horizon (1 yes, 0 no)".into(),
            Q::TipRms => "tip-path error RMS".into(),
            Q::Detection(k) => format!("detection delay, change {}", k + 1),
            Q::Back(k) => format!("back to adaptive after change {}", k + 1),
            Q::FalseAlarms => "false alarms".into(),
            Q::SteadyTip => "steady-state tip-path error".into(),
        }
    }
    fn unit(self) -> &'static str {
        match self {
            Q::MaxDeviation | Q::TipRms | Q::SteadyTip => "mm",
            Q::IdTime | Q::Back(_) => "s",
            Q::SteadyError | Q::MassRange => "kg",
            Q::RelError => "%",
            Q::Bounded | Q::FalseAlarms => "1",
            Q::Detection(_) => "ms",
        }
    }
    /// Higher is better only for "bounded".
    fn higher_is_better(self) -> bool {
        matches!(self, Q::Bounded)
    }
    fn read(self, out: &RunOutput, s: &Summary) -> Option<f64> {
        let mass = s.identification.iter().find(|i| i.unit == "kg");
        match self {
            Q::MaxDeviation => s.events.first().map(|e| e.max_deviation_mm),
            Q::IdTime => mass.and_then(|m| m.time),
            Q::SteadyError => mass.map(|m| m.steady_error_mean.abs()),
            Q::RelError => mass.map(|m| 100.0 * m.steady_error_mean.abs() / m.truth.abs()),
            Q::MassRange => {
                let name = format!("hat_{}", mass?.param);
                let t = out.tape.column("t")?;
                let h = out.tape.column(&name)?;
                let end = *t.last()?;
                let lo = t.partition_point(|&x| x < end - 2.0);
                let (a, b) = h[lo..]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                        (a.min(v), b.max(v))
                    });
                Some(b - a)
            }
            Q::Bounded => Some(if out.stop.is_horizon() { 1.0 } else { 0.0 }),
            Q::TipRms => Some(s.tip_error_rms_mm),
            Q::Detection(k) => s
                .switching
                .as_ref()?
                .changes
                .get(k)?
                .detection_delay
                .map(|d| 1e3 * d),
            Q::Back(k) => s.switching.as_ref()?.changes.get(k)?.back_to_adaptive_after,
            Q::FalseAlarms => s.switching.as_ref().map(|w| w.false_alarms as f64),
            Q::SteadyTip => Some(s.steady_tip_error_mean_mm),
        }
    }
}

/// One experiment: a built-in, settings for both variants, and what the thesis reports.
struct Exp {
    /// A [`THESIS_EXPERIMENTS`](sacm_io::thesis_experiments::THESIS_EXPERIMENTS) id.
    id: &'static str,
    figures: &'static [(Q, Option<f64>)],
    plot: &'static str,
    quick: bool,
}

impl Exp {
    fn def(&self) -> &'static ThesisExperiment {
        find(self.id)
            .expect("every reproduced experiment is defined")
            .0
    }
}

/// Why the default run does not beat the thesis's figure, as far as we know (the measured
/// evidence is in docs/REPRODUCTION_NOTES.md); written into the report for every row marked
/// "no".
fn why_not(id: &str, q: Q) -> &'static str {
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

const EXPERIMENTS: &[Exp] = &[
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

struct RunResult {
    values: Vec<Option<f64>>,
    stop: String,
}

fn run_one(e: &Exp, variant: &str, dir: &Path, plots: bool) -> Result<RunResult, CliError> {
    let s = load_scenario(&format!("{}/{variant}", e.id), &[])?;
    let mut r = resolve(&s)?;
    let out = r.simulation.run(&mut |_| {});
    let sum = summarize(
        &out.tape,
        &out.events,
        &out.saturated_steps,
        out.control_period,
        &r.metrics,
    );
    std::fs::create_dir_all(dir).map_err(|source| CliError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let text = toml::to_string(&r.scenario).expect("scenario serialises");
    std::fs::write(dir.join("scenario.toml"), text).map_err(|source| CliError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let js = crate::run_cmd::summary_json(&r.scenario, &out, &sum);
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&js).expect("json"),
    )
    .map_err(|source| CliError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    sacm_report::write_events_json(&out.events, dir.join("events.json"))?;
    if plots {
        sacm_report::plot_run(
            &out.tape,
            &out.events,
            dir,
            &format!("{} ({variant})", e.id),
        )?;
    }
    Ok(RunResult {
        values: e.figures.iter().map(|(q, _)| q.read(&out, &sum)).collect(),
        stop: out.stop.describe(),
    })
}

fn fmt(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(0.0) => "0".into(),
        Some(x) if x.abs() >= 100.0 => format!("{x:.1}"),
        Some(x) if x.abs() >= 1.0 => format!("{x:.2}"),
        Some(x) => format!("{x:.3}"),
    }
}

/// `default` beats `reference` (the thesis when it reports a value, else our faithful run).
fn better(q: Q, default: Option<f64>, reference: Option<f64>) -> Option<bool> {
    let (d, r) = (default?, reference?);
    Some(if q.higher_is_better() { d >= r } else { d <= r })
}

pub fn run(a: &ReproduceArgs) -> Result<(), CliError> {
    let out = PathBuf::from(&a.out);
    let jobs: Vec<(usize, &str)> = EXPERIMENTS
        .iter()
        .enumerate()
        .filter(|(_, e)| !a.quick || e.quick)
        .flat_map(|(i, _)| [(i, "faithful"), (i, "default")])
        .collect();
    let bar = if std::io::stderr().is_terminal() && std::env::var_os("CI").is_none() {
        let b = indicatif::ProgressBar::new(jobs.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {msg}")
                .expect("template"),
        );
        Some(b)
    } else {
        None
    };
    let results: Vec<Result<RunResult, CliError>> = jobs
        .par_iter()
        .map(|&(i, v)| {
            let e = &EXPERIMENTS[i];
            let r = run_one(e, v, &out.join(format!("{}-{v}", e.id)), !a.quick);
            if let Some(b) = &bar {
                b.inc(1);
                b.set_message(format!("{} {v}", e.id));
            }
            r
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut rows: Vec<Value> = Vec::new();
    let mut md = String::new();
    md.push_str("# Reproduction of the thesis's experiments\n\n");
    md.push_str("Generated by `sacm reproduce");
    if a.quick {
        md.push_str(" --quick");
    }
    md.push_str("`. Each experiment runs twice on the same trajectory, disturbance seed, torque limits and rates: **faithful** (the thesis's algorithms as written: its adaptive law, its energy estimator and discretisation, its switch-back criterion Eq. 5.34) and **default** (our defaults: composite adaptation, the torque estimator with Coulomb columns, the ultimate-bound criterion). *better* compares the default run with the thesis's value where it reports one, else with the faithful run. Every row marked **no** is explained below the table; the measurements behind the explanations are in `docs/REPRODUCTION_NOTES.md`.\n\n");
    md.push_str("| section | experiment | quantity | unit | thesis | faithful | default | better |\n|---|---|---|---|---|---|---|---|\n");
    let mut k = 0;
    let mut errors = Vec::new();
    let mut not_beaten = Vec::new();
    for &(i, _) in jobs.iter().step_by(2) {
        let e = &EXPERIMENTS[i];
        let (f, d) = (&results[k], &results[k + 1]);
        k += 2;
        for (j, (q, thesis)) in e.figures.iter().enumerate() {
            let fv = f.as_ref().ok().and_then(|r| r.values[j]);
            let dv = d.as_ref().ok().and_then(|r| r.values[j]);
            let b = better(*q, dv, thesis.or(fv));
            let why = (b == Some(false)).then(|| why_not(e.id, *q));
            if let Some(w) = why {
                not_beaten.push(format!("- `{}`, {}: {w}.\n", e.id, q.name()));
            }
            rows.push(json!({
                "section": e.def().section, "experiment": e.id, "scenario": e.def().scenario,
                "quantity": q.name(), "unit": q.unit(),
                "thesis": thesis, "faithful": fv, "default": dv, "better": b, "why": why,
            }));
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
                e.def().section,
                e.id,
                q.name(),
                q.unit(),
                fmt(*thesis),
                fmt(fv),
                fmt(dv),
                b.map_or("-".to_string(), |b| if b {
                    "yes".into()
                } else {
                    "**no**".into()
                })
            ));
        }
        for (r, v) in [(f, "faithful"), (d, "default")] {
            match r {
                Err(err) => errors.push(format!("{} {v}: {err}", e.id)),
                Ok(r) if r.stop != "horizon" => {
                    errors.push(format!("{} {v}: stopped: {}", e.id, r.stop))
                }
                _ => {}
            }
        }
    }
    if !not_beaten.is_empty() {
        md.push_str("\n## Where the default does not beat the thesis, and why\n\n");
        for w in &not_beaten {
            md.push_str(w);
        }
    }
    if !errors.is_empty() {
        md.push_str("\n## Runs that did not reach their horizon\n\n");
        for e in &errors {
            md.push_str(&format!("- {e}\n"));
        }
    }
    if !a.quick {
        md.push_str("\n## Figures\n\n");
        for e in EXPERIMENTS {
            md.push_str(&format!(
                "- {} `{}`: [faithful]({}-faithful/{}.png), [default]({}-default/{}.png)\n",
                e.def().section,
                e.id,
                e.id,
                e.plot,
                e.id,
                e.plot
            ));
        }
    }
    std::fs::create_dir_all(&out).map_err(|source| CliError::Write {
        path: out.display().to_string(),
        source,
    })?;
    let w = |name: &str, text: String| {
        std::fs::write(out.join(name), text).map_err(|source| CliError::Write {
            path: out.join(name).display().to_string(),
            source,
        })
    };
    w(
        "reproduction.json",
        serde_json::to_string_pretty(&rows).expect("json") + "\n",
    )?;
    w("REPRODUCTION.md", md)?;
    println!(
        "{} runs, {} figures -> {}",
        jobs.len(),
        rows.len(),
        out.join("REPRODUCTION.md").display()
    );
    for e in &errors {
        println!("  {e}");
    }
    Ok(())
}
