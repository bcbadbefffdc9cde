//! `sacm reproduce`: every experiment of Sections 4.6 and 5.7 and the switching cycle, each
//! with the thesis's algorithms as written ("faithful") and with our defaults ("default"),
//! on the same trajectory, disturbance seed, torque limits and rates (sacm-reproduce).
//! Writes `reproduction.json` (one row per reported figure) and `REPRODUCTION.md`.

use std::io::IsTerminal;
use std::path::PathBuf;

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

pub fn run(a: &ReproduceArgs) -> Result<(), CliError> {
    let out = PathBuf::from(&a.out);
    let bar = (std::io::stderr().is_terminal() && std::env::var_os("CI").is_none()).then(|| {
        let b = indicatif::ProgressBar::new(sacm_reproduce::run_count(a.quick) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {msg}")
                .expect("template"),
        );
        b
    });
    let r = sacm_reproduce::reproduce(&out, a.quick, &|name: &str| {
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(name.to_string());
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    outln!(
        "{} runs, {} figures -> {}",
        r.runs,
        r.rows.len(),
        r.report.display()
    );
    for e in &r.errors {
        outln!("  {e}");
    }
    Ok(())
}
