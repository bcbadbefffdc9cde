//! Box plots of a figure against the values of an axis (a sweep's `plots/`): per category a
//! box from the first to the third quartile, a line at the median and whiskers to the
//! smallest and largest value (no fences: every case is inside the whiskers), the count
//! under the label. The statistics come from the caller.

use std::path::Path;

use plotters::prelude::*;

use super::fonts::{ensure_font, font};
use super::{AXIS, GRID, MEASURED};
use crate::error::ReportError;

/// One category of a box plot: its label, how many values it has, and their smallest value,
/// quartiles and largest value (`None` without values; the caller computes them, e.g. with
/// `sacm_io::sweep::quantile`).
pub struct BoxGroup {
    pub label: String,
    pub count: usize,
    /// `[min, q1, median, q3, max]`.
    pub five: Option<[f64; 5]>,
}

/// Writes the box plot of `groups` as an SVG at `path`; a category without values is drawn
/// empty.
pub fn plot_boxes(
    groups: &[BoxGroup],
    title: &str,
    y_label: &str,
    path: impl AsRef<Path>,
) -> Result<(), ReportError> {
    let path = path.as_ref();
    let plot_err = |source: Box<dyn std::error::Error + Send + Sync>| ReportError::Plot {
        path: path.to_path_buf(),
        source,
    };
    ensure_font().map_err(|e| plot_err(e.into()))?;
    let (mut lo, mut hi) = groups
        .iter()
        .filter_map(|g| g.five)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), f| {
            (a.min(f[0]), b.max(f[4]))
        });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    let (lo, hi) = (lo - pad, hi + pad);
    let n = groups.len().max(1);
    let width = (160 + 110 * n as u32).clamp(480, 1400);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, 420)).into_drawing_area();
        let boxed = |e: DrawingAreaErrorKind<_>| plot_err(e.to_string().into());
        root.fill(&WHITE).map_err(boxed)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, font(16.0, 1))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
            .map_err(boxed)?;
        let labels: Vec<String> = groups
            .iter()
            .map(|g| format!("{} (n = {})", g.label, g.count))
            .collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(GRID)
            .bold_line_style(GRID)
            .axis_style(AXIS)
            .x_labels(n)
            .x_label_formatter(&|x| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < labels.len() {
                    labels[k as usize].clone()
                } else {
                    String::new()
                }
            })
            .x_label_style(font(11.0, 1))
            .y_label_style(font(11.0, 1))
            .y_desc(y_label)
            .axis_desc_style(font(12.0, 1))
            .draw()
            .map_err(boxed)?;
        let line = ShapeStyle::from(&AXIS).stroke_width(1);
        for (k, g) in groups.iter().enumerate() {
            let Some([min, q1, q2, q3, max]) = g.five else {
                continue;
            };
            let x = k as f64;
            let w = 0.3;
            chart
                .draw_series([Rectangle::new(
                    [(x - w, q1), (x + w, q3)],
                    ShapeStyle::from(&MEASURED.mix(0.35)).filled(),
                )])
                .map_err(boxed)?;
            chart
                .draw_series([
                    PathElement::new(
                        vec![
                            (x - w, q1),
                            (x + w, q1),
                            (x + w, q3),
                            (x - w, q3),
                            (x - w, q1),
                        ],
                        line,
                    ),
                    PathElement::new(
                        vec![(x - w, q2), (x + w, q2)],
                        ShapeStyle::from(&MEASURED).stroke_width(3),
                    ),
                    PathElement::new(vec![(x, q3), (x, max)], line),
                    PathElement::new(vec![(x, q1), (x, min)], line),
                    PathElement::new(vec![(x - w / 2.0, max), (x + w / 2.0, max)], line),
                    PathElement::new(vec![(x - w / 2.0, min), (x + w / 2.0, min)], line),
                ])
                .map_err(boxed)?;
        }
        root.present().map_err(boxed)?;
    }
    std::fs::write(path, svg).map_err(|e| ReportError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_plot_is_written_with_its_counts() {
        let dir = std::env::temp_dir().join(format!("sacm-box-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("b.svg");
        plot_boxes(
            &[
                BoxGroup {
                    label: "a".into(),
                    count: 3,
                    five: Some([1.0, 1.5, 2.0, 2.5, 3.0]),
                },
                BoxGroup {
                    label: "b".into(),
                    count: 0,
                    five: None,
                },
            ],
            "t",
            "y",
            &p,
        )
        .unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(
            svg.contains("a (n = 3)") && svg.contains("b (n = 0)"),
            "{svg}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
