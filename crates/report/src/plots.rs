//! Thesis-style figures of a run, each written as SVG and PNG.
//!
//! The PNGs are rasterised with an embedded DejaVu Sans (no system font or font library is
//! needed); the SVGs reference the generic `sans-serif` family, laid out with DejaVu metrics.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use sacm_core::sim::tape::{EventRecord, Tape};

use crate::error::{BoxedError, ReportError};

/// The embedded font (DejaVu Sans, Bitstream Vera licence, see `fonts/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
/// Family name under which the embedded font is registered, and which the SVGs reference.
pub const FONT_FAMILY: &str = "sans-serif";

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
/// Series longer than `DECIMATE_BUCKETS * 4` points are reduced to the first, minimum,
/// maximum and last point of each of `DECIMATE_BUCKETS` time buckets (which draws the same).
const DECIMATE_BUCKETS: usize = 2000;

const MEASURED: RGBColor = RGBColor(31, 119, 180);
const DESIRED: RGBColor = RGBColor(214, 39, 40);
const EVENT: RGBColor = RGBColor(120, 120, 120);
const GRID: RGBColor = RGBColor(228, 228, 228);
const AXIS: RGBColor = RGBColor(40, 40, 40);

fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
}

/// One drawn line: a label, its finite runs of `(t, y)` points (a gap at non-finite values).
struct Series {
    label: String,
    runs: Vec<Vec<(f64, f64)>>,
    color: RGBColor,
    dashed: bool,
}

struct Panel {
    caption: String,
    y_desc: String,
    series: Vec<Series>,
}

struct Figure {
    stem: &'static str,
    title: String,
    panels: Vec<Panel>,
}

/// Splits `(t, y)` at non-finite values and decimates long runs (see [`DECIMATE_BUCKETS`]).
fn runs(t: &[f64], y: &[f64], (t0, t1): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for (&ti, &yi) in t.iter().zip(y) {
        if ti.is_finite() && yi.is_finite() {
            run.push((ti, yi));
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    for r in &mut out {
        if r.len() > 4 * DECIMATE_BUCKETS {
            *r = decimate(r, (t0, t1));
        }
    }
    out
}

/// M4 decimation: per time bucket, the first, minimum, maximum and last point, in order.
fn decimate(run: &[(f64, f64)], (t0, t1): (f64, f64)) -> Vec<(f64, f64)> {
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    let bucket =
        |t: f64| (((t - t0) / span * DECIMATE_BUCKETS as f64) as usize).min(DECIMATE_BUCKETS - 1);
    let mut out = Vec::with_capacity(4 * DECIMATE_BUCKETS + 4);
    let mut i = 0;
    while i < run.len() {
        let b = bucket(run[i].0);
        let start = i;
        let (mut lo, mut hi) = (i, i);
        while i < run.len() && bucket(run[i].0) == b {
            if run[i].1 < run[lo].1 {
                lo = i;
            }
            if run[i].1 > run[hi].1 {
                hi = i;
            }
            i += 1;
        }
        let mut idx = [start, lo, hi, i - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(run[k]);
                last = k;
            }
        }
    }
    out
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens a degenerate range and pads a proper one by 5 % on each side, without overflowing.
fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    const LIMIT: f64 = 1e300;
    let (lo, hi) = (lo.clamp(-LIMIT, LIMIT), hi.clamp(-LIMIT, LIMIT));
    let half_span = 0.5 * hi - 0.5 * lo;
    let pad = if half_span > f64::EPSILON * hi.abs().max(lo.abs()) && half_span > 0.0 {
        0.1 * half_span
    } else if lo == 0.0 {
        1.0
    } else {
        0.1 * lo.abs()
    };
    (lo - pad, hi + pad)
}

/// Number of joints: the tape's joint names, or the highest `i` with a per-joint column.
fn joint_count(tape: &Tape) -> usize {
    let has = |i: usize| {
        ["q", "q_d", "e", "tau", "tau_cmd"]
            .iter()
            .any(|p| tape.column(&format!("{p}{i}")).is_some())
    };
    let mut n = tape.joints.len();
    while has(n + 1) {
        n += 1;
    }
    n
}

fn unit_of<'a>(tape: &'a Tape, name: &str) -> &'a str {
    tape.columns
        .iter()
        .find(|c| c.name == name)
        .map_or("", |c| c.unit.as_str())
}

fn position_desc(unit: &str) -> String {
    match unit {
        "m" => "position [m]".into(),
        "" | "rad" => "angle [rad]".into(),
        u => format!("position [{u}]"),
    }
}

fn error_desc(unit: &str) -> String {
    match unit {
        "" => "error [rad]".into(),
        u => format!("error [{u}]"),
    }
}

fn torque_desc(unit: &str) -> String {
    match unit {
        "N" => "force [N]".into(),
        "" | "N m" | "Nm" | "N*m" | "N·m" => "torque [N m]".into(),
        u => format!("torque [{u}]"),
    }
}

fn joint_caption(tape: &Tape, i: usize) -> String {
    match tape.joints.get(i - 1) {
        Some(name) if !name.is_empty() => format!("joint {i} ({name})"),
        _ => format!("joint {i}"),
    }
}

/// The figures that the tape has data for, with their decimated series.
fn figures(tape: &Tape, t: &[f64], t_range: (f64, f64), title: &str) -> Vec<Figure> {
    let n = joint_count(tape);
    let series = |name: &str, label: String, color, dashed| {
        tape.column(name).map(|y| Series {
            label,
            runs: runs(t, y, t_range),
            color,
            dashed,
        })
    };
    let with_title = |what: &str| {
        if title.is_empty() {
            what.to_string()
        } else {
            format!("{title}: {what}")
        }
    };
    let per_joint =
        |stem: &'static str, what: &str, make: &dyn Fn(usize) -> Option<Panel>| Figure {
            stem,
            title: with_title(what),
            panels: (1..=n).filter_map(make).collect(),
        };

    let tracking = per_joint("joint_tracking", "joint tracking", &|i| {
        let s: Vec<Series> = [
            series(
                &format!("q{i}"),
                format!("q{i} (measured)"),
                MEASURED,
                false,
            ),
            series(
                &format!("q_d{i}"),
                format!("q_d{i} (desired)"),
                DESIRED,
                true,
            ),
        ]
        .into_iter()
        .flatten()
        .collect();
        let unit_col = if tape.column(&format!("q{i}")).is_some() {
            format!("q{i}")
        } else {
            format!("q_d{i}")
        };
        (!s.is_empty()).then(|| Panel {
            caption: joint_caption(tape, i),
            y_desc: position_desc(unit_of(tape, &unit_col)),
            series: s,
        })
    });
    let errors = per_joint("servo_errors", "servo errors", &|i| {
        let name = format!("e{i}");
        series(&name, format!("e{i} = q_d{i} - q{i}"), MEASURED, false).map(|s| Panel {
            caption: joint_caption(tape, i),
            y_desc: error_desc(unit_of(tape, &name)),
            series: vec![s],
        })
    });
    let torques = per_joint("torques", "joint torques", &|i| {
        let s: Vec<Series> = [
            series(
                &format!("tau{i}"),
                format!("tau{i} (applied)"),
                MEASURED,
                false,
            ),
            series(
                &format!("tau_cmd{i}"),
                format!("tau_cmd{i} (commanded)"),
                DESIRED,
                true,
            ),
        ]
        .into_iter()
        .flatten()
        .collect();
        let unit_col = if tape.column(&format!("tau{i}")).is_some() {
            format!("tau{i}")
        } else {
            format!("tau_cmd{i}")
        };
        (!s.is_empty()).then(|| Panel {
            caption: joint_caption(tape, i),
            y_desc: torque_desc(unit_of(tape, &unit_col)),
            series: s,
        })
    });
    let tip = Figure {
        stem: "tip_path_error",
        title: with_title("tip path error"),
        panels: series("tip_error", "tip error |p - p_d|".into(), MEASURED, false)
            .map(|s| Panel {
                caption: String::new(),
                y_desc: match unit_of(tape, "tip_error") {
                    "" => "tip error [mm]".into(),
                    u => format!("tip error [{u}]"),
                },
                series: vec![s],
            })
            .into_iter()
            .collect(),
    };
    // The thesis's identification figures: estimated masses (and first moments) against the
    // plant's true values, when the controller estimates (columns hat_x, true_x).
    let mut est_panels: Vec<Panel> = Vec::new();
    for wanted in ["kg", "kg m"] {
        for c in &tape.columns {
            let Some(name) = c.name.strip_prefix("hat_") else {
                continue;
            };
            if c.unit != wanted || est_panels.len() >= 4 {
                continue;
            }
            let s: Vec<Series> = [
                series(&c.name, format!("{name} (estimate)"), MEASURED, false),
                series(
                    &format!("true_{name}"),
                    format!("{name} (true)"),
                    DESIRED,
                    true,
                ),
            ]
            .into_iter()
            .flatten()
            .collect();
            est_panels.push(Panel {
                caption: name.to_string(),
                y_desc: format!("{name} [{}]", c.unit),
                series: s,
            });
        }
    }
    let estimates = Figure {
        stem: "estimates",
        title: with_title("parameter estimates"),
        panels: est_panels,
    };
    // The supervisor's mode timeline and its monitor (columns mode, detect_*).
    let mut mode_panels: Vec<Panel> = Vec::new();
    if let Some(m) = series("mode", "mode (0 PD, 1 adaptive)".into(), MEASURED, false) {
        let mut v = vec![m];
        v.extend(series("blend", "blend weight".into(), DESIRED, true));
        mode_panels.push(Panel {
            caption: "mode".into(),
            y_desc: "mode [0 PD, 1 adaptive]".into(),
            series: v,
        });
        let d: Vec<Series> = [
            series("detect_signal", "monitor residual".into(), MEASURED, false),
            series("detect_threshold", "alarm threshold".into(), DESIRED, true),
        ]
        .into_iter()
        .flatten()
        .collect();
        if !d.is_empty() {
            mode_panels.push(Panel {
                caption: "change detector".into(),
                y_desc: "monitor residual".into(),
                series: d,
            });
        }
    }
    let modes = Figure {
        stem: "mode_timeline",
        title: with_title("supervisor mode"),
        panels: mode_panels,
    };
    [tracking, errors, tip, torques, estimates, modes]
        .into_iter()
        .filter(|f| !f.panels.is_empty())
        .collect()
}

/// The tick spacing plotters picks for `max_points` ticks: the smallest 1, 2 or 5 times a
/// power of ten that gives at most that many ticks.
fn tick_step(span: f64, max_points: usize) -> f64 {
    let max_points = max_points.max(2) as f64;
    let mut k = (span / max_points).log10().floor() as i32 - 1;
    loop {
        for m in [1.0, 2.0, 5.0] {
            let step = m * 10f64.powi(k);
            if (span / step).floor() + 1.0 <= max_points {
                return step;
            }
        }
        k += 1;
    }
}

/// Formats tick labels with as many decimals as the tick spacing needs (scientific notation
/// for very small or large magnitudes), and never as `-0`.
fn tick_formatter((lo, hi): (f64, f64), ticks: usize) -> impl Fn(&f64) -> String {
    let span = hi - lo;
    let step = if span > 0.0 && span.is_finite() {
        tick_step(span, ticks)
    } else {
        1.0
    };
    let exp10 = step.log10().floor() as i32;
    let max_abs = lo.abs().max(hi.abs());
    let scientific = max_abs >= 1e5 || (max_abs < 1e-3 && max_abs > 0.0);
    let digits = if scientific {
        (max_abs.log10().floor() as i32 - exp10).clamp(0, 6) as usize
    } else {
        (-exp10).clamp(0, 12) as usize
    };
    move |v: &f64| {
        let v = if v.abs() < 1e-6 * step { 0.0 } else { *v };
        if scientific && v == 0.0 {
            "0".to_string()
        } else if scientific {
            format!("{v:.digits$e}")
        } else {
            format!("{v:.digits$}")
        }
    }
}

/// Picks the corner of the plot where the legend covers the fewest data points.
fn legend_position(
    panel: &Panel,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    bottom: bool,
    single: bool,
) -> SeriesLabelPosition {
    let plot_w = f64::from(WIDTH - Y_LABEL_AREA - 20);
    let panel_h = if single {
        SINGLE_PANEL_HEIGHT
    } else {
        PANEL_HEIGHT
    };
    let caption = if panel.caption.is_empty() { 0 } else { 22 };
    let plot_h = f64::from(panel_h - caption - if bottom { 52 } else { 32 });
    let chars = panel
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let fx = ((36.0 + 6.5 * chars as f64) / plot_w).min(1.0);
    let fy = ((12.0 + 17.0 * panel.series.len() as f64) / plot_h).min(1.0);
    let (wx, wy) = (fx * (x1 - x0), fy * (y1 - y0));
    let corners = [
        (SeriesLabelPosition::UpperRight, x1 - wx, x1, y1 - wy, y1),
        (SeriesLabelPosition::UpperLeft, x0, x0 + wx, y1 - wy, y1),
        (SeriesLabelPosition::LowerRight, x1 - wx, x1, y0, y0 + wy),
        (SeriesLabelPosition::LowerLeft, x0, x0 + wx, y0, y0 + wy),
    ];
    let covered = |&(_, ax, bx, ay, by): &(SeriesLabelPosition, f64, f64, f64, f64)| {
        panel
            .series
            .iter()
            .flat_map(|s| s.runs.iter().flatten())
            .filter(|(x, y)| *x >= ax && *x <= bx && *y >= ay && *y <= by)
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for c in corners {
        let n = covered(&c);
        if n < best.0 {
            best = (n, c.0);
        }
    }
    best.1
}

fn font(size: f64, scale: u32) -> FontDesc<'static> {
    (FONT_FAMILY, size * f64::from(scale)).into_font()
}

fn short_label(kind: &str) -> String {
    const MAX: usize = 16;
    if kind.chars().count() > MAX {
        let mut s: String = kind.chars().take(MAX - 1).collect();
        s.push('…');
        s
    } else {
        kind.to_string()
    }
}

fn figure_size(fig: &Figure, scale: u32) -> (u32, u32) {
    let panels = if fig.panels.len() == 1 && fig.panels[0].caption.is_empty() {
        SINGLE_PANEL_HEIGHT
    } else {
        PANEL_HEIGHT * fig.panels.len() as u32
    };
    (WIDTH * scale, (TITLE_HEIGHT + panels) * scale)
}

type DrawResult = Result<(), BoxedError>;

fn boxed<E: std::error::Error + Send + Sync + 'static>(e: E) -> BoxedError {
    Box::new(e)
}

/// Draws a figure on any backend, at `scale` times the SVG pixel size.
fn draw_figure<DB>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    events: &[EventRecord],
    t_range: (f64, f64),
    scale: u32,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let s = scale;
    let si = s as i32;
    root.fill(&WHITE).map_err(boxed)?;
    let body = root
        .margin(6 * s, 0, 0, 0)
        .titled(&fig.title, font(16.0, s).color(&BLACK))
        .map_err(boxed)?;
    let areas = body.split_evenly((fig.panels.len(), 1));
    let (x0, x1) = t_range;
    // Events inside the time axis, with a label row each so that close labels do not overlap.
    let mut shown: Vec<(f64, String, i32)> = Vec::new();
    for e in events
        .iter()
        .filter(|e| e.t.is_finite() && e.t >= x0 && e.t <= x1)
    {
        let row = match shown.last() {
            Some(&(tp, _, r)) if e.t - tp < 0.12 * (x1 - x0) => (r + 1) % 3,
            _ => 0,
        };
        shown.push((e.t, short_label(&e.kind), row));
    }

    for (k, (area, panel)) in areas.iter().zip(&fig.panels).enumerate() {
        let bottom = k + 1 == fig.panels.len();
        let y_range = padded(
            finite_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.runs.iter().flatten().map(|p| p.1)),
            )
            .unwrap_or((-1.0, 1.0)),
        );
        let mut builder = ChartBuilder::on(area);
        builder
            .margin_left(6 * s)
            .margin_right(14 * s)
            .margin_top(4 * s)
            .margin_bottom(4 * s)
            .x_label_area_size(if bottom { 44 } else { 24 } * s)
            .y_label_area_size(Y_LABEL_AREA * s);
        if !panel.caption.is_empty() {
            builder.caption(&panel.caption, font(13.0, s).color(&AXIS));
        }
        let mut chart = builder
            .build_cartesian_2d(x0..x1, y_range.0..y_range.1)
            .map_err(boxed)?;
        let x_fmt = tick_formatter((x0, x1), 10);
        let y_fmt = tick_formatter(y_range, 6);
        let mut mesh = chart.configure_mesh();
        mesh.bold_line_style(GRID.stroke_width(s))
            .light_line_style(TRANSPARENT)
            .axis_style(AXIS.stroke_width(s))
            .set_all_tick_mark_size(4 * si)
            .label_style(font(11.0, s).color(&AXIS))
            .axis_desc_style(font(12.0, s).color(&BLACK))
            .x_labels(10)
            .y_labels(6)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .y_desc(panel.y_desc.as_str());
        if bottom {
            mesh.x_desc("time [s]");
        }
        mesh.draw().map_err(boxed)?;

        let event_style = EVENT.stroke_width(s);
        for (t, _, _) in &shown {
            chart
                .draw_series(DashedLineSeries::new(
                    [(*t, y_range.0), (*t, y_range.1)],
                    4 * si,
                    3 * si,
                    event_style,
                ))
                .map_err(boxed)?;
        }

        for series in &panel.series {
            let style = series.color.stroke_width(s);
            for (r, run) in series.runs.iter().enumerate() {
                let anno = if series.dashed {
                    chart.draw_series(DashedLineSeries::new(
                        run.iter().copied(),
                        7 * si,
                        4 * si,
                        style,
                    ))
                } else {
                    chart.draw_series(LineSeries::new(run.iter().copied(), style))
                }
                .map_err(boxed)?;
                if r > 0 {
                    continue;
                }
                let anno = anno.label(series.label.as_str());
                if series.dashed {
                    anno.legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new([(0, 0), (7 * si, 0)], style)
                            + PathElement::new([(11 * si, 0), (18 * si, 0)], style)
                    });
                } else {
                    anno.legend(move |(x, y)| PathElement::new([(x, y), (x + 18 * si, y)], style));
                }
            }
        }

        if k == 0 {
            for (t, label, row) in &shown {
                let at = EmptyElement::at((*t, y_range.1))
                    + Text::new(
                        label.clone(),
                        (3 * si, (3 + 13 * row) * si),
                        font(10.0, s).color(&EVENT),
                    );
                chart.draw_series(std::iter::once(at)).map_err(boxed)?;
            }
        }

        chart
            .configure_series_labels()
            .position(legend_position(
                panel,
                (x0, x1),
                y_range,
                bottom,
                fig.panels.len() == 1,
            ))
            .margin(6 * s)
            .legend_area_size(24 * s)
            .label_font(font(11.0, s).color(&BLACK))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(190, 190, 190).stroke_width(s))
            .draw()
            .map_err(boxed)?;
    }
    root.present().map_err(boxed)?;
    Ok(())
}

fn write_svg(
    path: &Path,
    fig: &Figure,
    events: &[EventRecord],
    t_range: (f64, f64),
) -> Result<(), ReportError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure_size(fig, 1)).into_drawing_area();
        draw_figure(&root, fig, events, t_range, 1).map_err(|source| ReportError::Plot {
            path: path.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(path, svg).map_err(|e| ReportError::io(path, e))
}

fn write_png(
    path: &Path,
    fig: &Figure,
    events: &[EventRecord],
    t_range: (f64, f64),
) -> Result<(), ReportError> {
    let (w, h) = figure_size(fig, PNG_SCALE);
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_figure(&root, fig, events, t_range, PNG_SCALE).map_err(|source| {
            ReportError::Plot {
                path: path.to_path_buf(),
                source,
            }
        })?;
    }
    let png_err = |source| ReportError::Png {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(|e| ReportError::io(path, e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Balanced);
    let mut writer = encoder.write_header().map_err(png_err)?;
    writer.write_image_data(&rgb).map_err(png_err)?;
    writer.finish().map_err(png_err)
}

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
    let Some(t_range) = finite_range(t.iter().copied()) else {
        return Ok(Vec::new());
    };
    let t_range = if t_range.1 > t_range.0 {
        t_range
    } else {
        padded(t_range)
    };
    ensure_font().map_err(|reason| ReportError::Plot {
        path: out_dir.to_path_buf(),
        source: reason.into(),
    })?;
    std::fs::create_dir_all(out_dir).map_err(|e| ReportError::io(out_dir, e))?;
    let mut written = Vec::new();
    for fig in figures(tape, t, t_range, title) {
        let svg = out_dir.join(format!("{}.svg", fig.stem));
        write_svg(&svg, &fig, events, t_range)?;
        written.push(svg);
        let png = out_dir.join(format!("{}.png", fig.stem));
        write_png(&png, &fig, events, t_range)?;
        written.push(png);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_step_matches_plotters_choices() {
        assert_eq!(tick_step(5.0, 10), 1.0);
        assert_eq!(tick_step(0.5, 6), 0.1);
        assert_eq!(tick_step(60.0, 10), 10.0);
        assert_eq!(tick_step(0.021, 6), 0.005);
    }

    #[test]
    fn tick_labels_have_uniform_decimals_and_no_negative_zero() {
        let f = tick_formatter((-0.42, 0.52), 6);
        assert_eq!(f(&-0.2), "-0.2");
        assert_eq!(f(&-1e-17), "0.0");
        assert_eq!(f(&0.4), "0.4");
        let f = tick_formatter((-0.0105, 0.0095), 6);
        assert_eq!(f(&0.005), "0.005");
        assert_eq!(f(&0.0), "0.000");
        let f = tick_formatter((0.0, 2e-5), 6);
        assert_eq!(f(&1e-5), "1.0e-5");
        assert_eq!(tick_formatter((0.0, 60.0), 10)(&20.0), "20");
    }

    #[test]
    fn padding_never_overflows_or_collapses() {
        let (lo, hi) = padded((-f64::MAX, f64::MAX));
        assert!(lo.is_finite() && hi.is_finite() && lo < hi);
        assert_eq!(padded((0.0, 0.0)), (-1.0, 1.0));
        let (lo, hi) = padded((2.0, 2.0));
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded((0.0, 1.0));
        assert!((lo + 0.05).abs() < 1e-12 && (hi - 1.05).abs() < 1e-12);
    }

    #[test]
    fn decimation_keeps_extremes_order_and_gaps() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
        y[50_000] = 5.0; // a spike must survive
        y[70_000] = f64::NAN; // a gap splits the line
        let r = runs(&t, &y, (t[0], t[n - 1]));
        assert_eq!(r.len(), 2);
        let total: usize = r.iter().map(Vec::len).sum();
        assert!(total <= 4 * DECIMATE_BUCKETS + 8, "{total} points");
        assert!(r[0].iter().any(|p| p.1 == 5.0));
        assert!(r.iter().all(|run| run.windows(2).all(|w| w[0].0 < w[1].0)));
        assert_eq!(r[0].first().unwrap().0, 0.0);
        assert_eq!(r[1].last().unwrap().0, t[n - 1]);
        // Short series are kept as they are.
        assert_eq!(runs(&t[..10], &y[..10], (0.0, 1.0))[0].len(), 10);
    }
}
