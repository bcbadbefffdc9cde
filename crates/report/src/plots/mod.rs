//! Thesis-style figures of a run, each written as SVG and PNG.
//!
//! The PNGs are rasterised with an embedded DejaVu Sans (no system font or font library is
//! needed); the SVGs reference the generic `sans-serif` family, laid out with DejaVu metrics.

mod boxplot;
mod draw;
mod figures;
mod fonts;
mod layout;
mod series;
mod stream;

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;
use sacm_core::sim::tape::{EventRecord, RowSink, Tape};

use crate::error::ReportError;
pub use boxplot::{plot_boxes, BoxGroup};
use draw::{write_png, write_svg};
use figures::figures;
use fonts::ensure_font;
pub use fonts::FONT_FAMILY;
use series::{finite_range, padded};
pub use stream::PlotStream;

/// The figures [`plot_run`] draws, by file stem.
pub const FIGURES: [&str; 6] = [
    "joint_tracking",
    "servo_errors",
    "tip_path_error",
    "torques",
    "estimates",
    "mode_timeline",
];

/// Width of a figure in SVG pixels (the PNG is rendered at [`PNG_SCALE`] times this).
const WIDTH: u32 = 900;
/// Height of one joint's subplot, and of a single-panel figure's panel.
const PANEL_HEIGHT: u32 = 230;
const SINGLE_PANEL_HEIGHT: u32 = 330;
const TITLE_HEIGHT: u32 = 40;
const Y_LABEL_AREA: u32 = 66;
/// Resolution multiplier of the PNGs relative to the SVGs.
pub const PNG_SCALE: u32 = 2;

const MEASURED: RGBColor = RGBColor(31, 119, 180);
const DESIRED: RGBColor = RGBColor(214, 39, 40);
const EVENT: RGBColor = RGBColor(120, 120, 120);
const GRID: RGBColor = RGBColor(228, 228, 228);
const AXIS: RGBColor = RGBColor(40, 40, 40);

/// Draws the run's figures into `out_dir` (created if missing), each as `<stem>.svg` and
/// `<stem>.png`, and returns the paths written (SVG then PNG, figure by figure):
///
/// - `joint_tracking`: `q{i}` (solid) and `q_d{i}` (dashed), one subplot per joint;
/// - `servo_errors`: `e{i}`, one subplot per joint;
/// - `tip_path_error`: `tip_error` in mm;
/// - `torques`: `tau{i}` (solid) and `tau_cmd{i}` (dashed, if present), one subplot per joint.
///
/// A figure (or a joint's subplot) whose columns are all missing is skipped, and an empty
/// tape draws nothing. Every event inside the time axis is drawn as a vertical dashed line,
/// labelled with its (shortened) `kind` in the top subplot. Non-finite samples leave gaps.
/// The output is deterministic.
pub fn plot_run(
    tape: &Tape,
    events: &[EventRecord],
    out_dir: impl AsRef<Path>,
    title: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let out_dir = out_dir.as_ref();
    crate::writers::checked_len(tape, out_dir)?;
    let t = tape.column("t").ok_or_else(|| ReportError::InvalidTape {
        path: out_dir.to_path_buf(),
        reason: "the tape has no `t` column".into(),
    })?;
    let Some(seen) = finite_range(t.iter().copied()) else {
        return Ok(Vec::new());
    };
    let Some(t_range) = time_axis(seen, out_dir)? else {
        return Ok(Vec::new());
    };
    let mut stream = PlotStream::new(t_range);
    stream.rows(tape, 0..tape.len(), events);
    stream.finish(events, out_dir, title)
}

/// The range of the finite values of `t` (`None`: none).
pub fn finite_span(t: &[f64]) -> Option<(f64, f64)> {
    finite_range(t.iter().copied())
}

/// The time axis over `t_range`: itself, padded when it is a single instant.
pub fn time_span(t_range: (f64, f64)) -> (f64, f64) {
    if t_range.1 > t_range.0 {
        t_range
    } else {
        padded(t_range)
    }
}

/// The time axis of the finite times' range `t_range` ([`time_span`]), with the font loaded
/// and `out_dir` created.
fn time_axis(t_range: (f64, f64), out_dir: &Path) -> Result<Option<(f64, f64)>, ReportError> {
    let t_range = time_span(t_range);
    ensure_font().map_err(|reason| ReportError::Plot {
        path: out_dir.to_path_buf(),
        source: reason.into(),
    })?;
    std::fs::create_dir_all(out_dir).map_err(|e| ReportError::io(out_dir, e))?;
    Ok(Some(t_range))
}

/// Colour of a second prediction (the consistent fit).
const SECOND: RGBColor = RGBColor(44, 160, 44);

/// The identification's figure `torque_fit.svg` / `.png` in `out_dir`: per joint, the measured
/// torque (solid) and each prediction (dashed) over the held-out samples. `measured` and
/// each prediction are `t.len() x joints.len()` row-major.
pub fn plot_torque_fit(
    t: &[f64],
    joints: &[String],
    measured: &[f64],
    predictions: &[(&str, &[f64])],
    out_dir: impl AsRef<Path>,
    title: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let out_dir = out_dir.as_ref();
    let Some(seen) = finite_range(t.iter().copied()) else {
        return Ok(Vec::new());
    };
    let Some(t_range) = time_axis(seen, out_dir)? else {
        return Ok(Vec::new());
    };
    let n = joints.len();
    let column =
        |v: &[f64], j: usize| -> Vec<f64> { v.iter().skip(j).step_by(n.max(1)).copied().collect() };
    let panels = (0..n)
        .map(|j| {
            let mut series = vec![series::Series {
                label: "measured".into(),
                runs: series::runs(t, &column(measured, j), t_range),
                color: MEASURED,
                dashed: false,
                dense: series::dense(t.len()),
            }];
            for (k, (label, p)) in predictions.iter().enumerate() {
                series.push(series::Series {
                    label: label.to_string(),
                    runs: series::runs(t, &column(p, j), t_range),
                    color: if k == 0 { DESIRED } else { SECOND },
                    dashed: true,
                    dense: series::dense(t.len()),
                });
            }
            series::Panel {
                caption: joints[j].clone(),
                y_desc: "torque [N m]".into(),
                series,
            }
        })
        .collect();
    let fig = series::Figure {
        stem: "torque_fit",
        title: title.to_string(),
        panels,
    };
    let svg = out_dir.join("torque_fit.svg");
    write_svg(&svg, &fig, &[], t_range)?;
    let png = out_dir.join("torque_fit.png");
    write_png(&png, &fig, &[], t_range)?;
    Ok(vec![svg, png])
}

/// [`plot_torque_fit`] of an identification: the raw measured torque, the plain fit's, the
/// consistent fit's and the given model's predictions on the held-out samples.
pub fn plot_identification(
    id: &sacm_core::identification::Identification,
    joints: &[String],
    out_dir: impl AsRef<Path>,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut preds: Vec<(&str, &[f64])> = vec![("plain fit", &id.prediction)];
    if let Some(c) = &id.consistent {
        preds.push(("consistent fit", &c.prediction));
    }
    preds.push(("given model", &id.model_prediction));
    plot_torque_fit(
        &id.test_t,
        joints,
        &id.test_tau,
        &preds,
        out_dir,
        "measured and predicted torque (held-out samples)",
    )
}
