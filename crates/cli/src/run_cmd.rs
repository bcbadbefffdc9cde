//! `sacm run`, `sacm list` and `sacm bench sim`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use sacm_io::resolve::resolve;
use sacm_io::scenario::{
    load_scenario, Scenario, BUILTIN_SCENARIOS, DEFAULT_SCENARIO, SIM_BENCH_SCENARIO,
};

use crate::CliError;

#[derive(Args)]
pub struct RunArgs {
    /// A scenario file (.toml) or a built-in name (see `sacm list`); default: the built-in
    /// default scenario.
    pub scenario: Option<String>,
    /// Output directory (default: `out/<scenario name>`).
    #[arg(long)]
    pub out: Option<String>,
    /// Override a scenario value: key.path=value (TOML syntax), repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
    /// Print the resolved scenario (every default spelled out) and exit without running.
    #[arg(long)]
    pub dump_scenario: bool,
}

pub fn list() {
    for (name, what, _) in BUILTIN_SCENARIOS {
        let mark = if name == DEFAULT_SCENARIO {
            " (default)"
        } else {
            ""
        };
        outln!("{name:<28} {what}{mark}");
    }
    outln!("\nthesis experiments (ID runs our defaults, ID/faithful the thesis's algorithms):");
    for e in sacm_io::thesis_experiments::THESIS_EXPERIMENTS {
        outln!("{:<28} {} (built-in {})", e.id, e.section, e.scenario);
    }
}

/// A progress bar on a terminal, shown once a run has taken a second; none in CI or a pipe.
struct Progress {
    start: Instant,
    total: f64,
    bar: Option<indicatif::ProgressBar>,
    enabled: bool,
}

impl Progress {
    fn new(total: f64) -> Self {
        let enabled = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
        Self {
            start: Instant::now(),
            total,
            bar: None,
            enabled,
        }
    }
    fn tick(&mut self, t: f64) {
        if !self.enabled {
            return;
        }
        if self.bar.is_none() && self.start.elapsed().as_secs_f64() > 1.0 {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% simulated {msg}")
                    .expect("template"),
            );
            self.bar = Some(bar);
        }
        if let Some(b) = &self.bar {
            b.set_position((1000.0 * t / self.total) as u64);
            b.set_message(format!("{t:.2} s"));
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

pub fn run(a: &RunArgs) -> Result<i32, CliError> {
    let name = a
        .scenario
        .clone()
        .unwrap_or_else(|| DEFAULT_SCENARIO.to_string());
    let scenario = load_scenario(&name, &a.sets)?;
    let resolved = resolve(&scenario)?;
    let resolved_text = toml::to_string(&resolved.scenario).expect("scenario serialises");
    if a.dump_scenario {
        out!("{resolved_text}");
        return Ok(0);
    }
    let dir = PathBuf::from(
        a.out
            .clone()
            .unwrap_or_else(|| format!("out/{}", resolved.scenario.name)),
    );
    std::fs::create_dir_all(&dir).map_err(|e| CliError::Write {
        path: dir.display().to_string(),
        source: e,
    })?;
    let mut resolved = resolved;
    let mut progress = Progress::new(resolved.scenario.duration);
    // The time series streams into the folder as the run goes: memory does not grow with
    // the horizon.
    let ran = sacm_io::run_dir::run_into_dir(&mut resolved, &dir, &resolved_text, &mut |t| {
        progress.tick(t)
    })?;
    progress.finish();
    let s = &resolved.scenario;
    let run = &ran.report;
    let (out, summary, payload) = (&run.output, &run.summary, &run.payload);
    if !ran.csv_written && s.output.csv == sacm_io::scenario::CsvChoice::default() {
        errln!(
            "note: timeseries.csv not written: {} values, above output.csv = \"auto\"'s {} (output.csv = true writes it; timeseries.parquet has them all)",
            ran.values,
            sacm_io::scenario::CSV_AUTO_VALUES
        );
    }
    outln!(
        "{}: {} ({} rows) -> {}",
        s.name,
        out.stop.describe(),
        summary.rows,
        dir.display()
    );
    outln!(
        "tip error max {:.4} mm, rms {:.4} mm; steady state {:.4} mm",
        summary.tip_error_max_mm,
        summary.tip_error_rms_mm,
        summary.steady_tip_error_mean_mm
    );
    for e in &summary.events {
        outln!(
            "event {} at {} s: max deviation {:.4} mm, re-converged {}",
            e.kind,
            e.t,
            e.max_deviation_mm,
            e.reconverge_time.map_or(
                "never (outside the band at the window's end)".to_string(),
                |r| format!("after {r:.3} s")
            )
        );
    }
    for i in summary.identification.iter().filter(|i| i.unit == "kg") {
        outln!(
            "{}: estimate {:.4} {} (truth {:.4}), identified {} (band {:.3}), steady error {:.4} +- {:.4}",
            i.param,
            i.estimate,
            i.unit,
            i.truth,
            i.time.map_or("never".to_string(), |t| format!(
                "after {t:.3} s from t = {}",
                i.truth_changed_at
            )),
            i.band,
            i.steady_error_mean,
            i.steady_error_spread
        );
    }
    if let Some(sw) = &summary.switching {
        outln!(
            "supervisor: {} switches to PD, {} to adaptive (first at {}), {} false alarms, {:.2} s in PD",
            sw.to_pd,
            sw.to_adaptive,
            sw.first_adaptive_at
                .map_or("never".to_string(), |t| format!("{t:.3} s")),
            sw.false_alarms,
            sw.time_in_pd
        );
        for c in &sw.changes {
            outln!(
                "  {} at {} s: detected {}, back to adaptive {}",
                c.kind,
                c.t,
                c.detection_delay
                    .map_or("never".to_string(), |d| format!("after {:.0} ms", 1e3 * d)),
                c.back_to_adaptive_after
                    .map_or("never".to_string(), |d| format!("after {d:.3} s"))
            );
        }
    }
    if let Some(p) = &payload {
        crate::payload_summary::print(p, out);
    }
    if out.stop.is_horizon() {
        Ok(0)
    } else {
        errln!(
            "error: the run {}; everything computed up to then is in {}",
            out.stop.describe(),
            dir.display()
        );
        Ok(3)
    }
}

#[derive(Args)]
pub struct BenchSimArgs {
    /// A scenario file or built-in name (default: the default scenario).
    pub scenario: Option<String>,
    /// Timed repetitions; the median is reported.
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Override a scenario value: KEY.PATH=VALUE (repeatable), as for `sacm run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Simulated seconds per wall second of the whole loop (every control step recorded). When
/// the scenario runs generated dynamics kernels, the same scenario with the generic
/// recursions (`model.kernels = "generic"`) is timed too, the two alternating, and printed
/// on a second line.
pub fn bench(a: &BenchSimArgs) -> Result<(), CliError> {
    let name = a
        .scenario
        .clone()
        .unwrap_or_else(|| SIM_BENCH_SCENARIO.to_string());
    let scenario = load_scenario(&name, &a.sets)?;
    let kernel = resolve(&scenario)?
        .simulation
        .plant
        .model
        .generated_kernel();
    let mut generic = scenario.clone();
    generic.model.kernels = sacm_io::scenario::KernelChoice::Generic;
    let time = |s: &Scenario| -> Result<f64, CliError> {
        let mut sim = resolve(s)?.simulation;
        let start = Instant::now();
        let out = sim.run(&mut |_| {});
        let wall = start.elapsed().as_secs_f64();
        std::hint::black_box(&out);
        Ok(s.duration / wall)
    };
    let (mut factors, mut generic_factors) = (vec![], vec![]);
    for _ in 0..a.reps.max(1) {
        factors.push(time(&scenario)?);
        if kernel.is_some() {
            generic_factors.push(time(&generic)?);
        }
    }
    let median = |f: &mut Vec<f64>| {
        f.sort_by(f64::total_cmp);
        f[f.len() / 2]
    };
    outln!("real-time factor {:.1}", median(&mut factors));
    if let Some(k) = kernel {
        outln!(
            "real-time factor {:.1} with the generic recursions instead of the generated kernels ({k})",
            median(&mut generic_factors)
        );
    }
    Ok(())
}
