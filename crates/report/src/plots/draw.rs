//! Drawing a figure on a plotters backend, and writing it as SVG or PNG.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use sacm_core::sim::tape::EventRecord;

use super::fonts::font;
use super::layout::{figure_size, legend_position, tick_formatter};
use super::series::{finite_range, padded, Figure};
use super::{AXIS, EVENT, GRID, PNG_SCALE, Y_LABEL_AREA};
use crate::error::{BoxedError, ReportError};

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
            // A dense dashed line is drawn solid and lighter (DENSE_SAMPLES_PER_BUCKET).
            let dashed = series.dashed && !series.dense;
            let style = if series.dashed && series.dense {
                series.color.mix(0.45).stroke_width(s)
            } else {
                series.color.stroke_width(s)
            };
            for (r, run) in series.runs.iter().enumerate() {
                let anno = if dashed {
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
                if dashed {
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

pub(super) fn write_svg(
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

pub(super) fn write_png(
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
