//! Box plots of a figure against the values of an axis (a sweep's `plots/`): per category a
//! box from the first to the third quartile, a line at the median and whiskers to the
//! smallest and largest value (no fences: every case is inside the whiskers), the count
//! under the label.

use std::path::Path;

use plotters::prelude::*;

use super::fonts::{ensure_font, font};
use super::{AXIS, GRID, MEASURED};
use crate::error::ReportError;

/// One category of a box plot: its label and its values (non-finite ones are left out).
pub struct BoxGroup {
    pub label: String,
    pub values: Vec<f64>,
}

/// The q-quantile of sorted `x` by linear interpolation (numpy's default).
fn quantile(x: &[f64], q: f64) -> f64 {
    let h = q * (x.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    x[lo] + (h - lo as f64) * (x[hi] - x[lo])
}

/// Writes the box plot of `groups` as an SVG at `path`; a category without finite values
/// is drawn empty (its count 0).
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
    let sorted: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| {
            let mut v: Vec<f64> = g.values.iter().copied().filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            v
        })
        .collect();
    let (mut lo, mut hi) = sorted
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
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
            .zip(&sorted)
            .map(|(g, v)| format!("{} (n = {})", g.label, v.len()))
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
        for (k, v) in sorted.iter().enumerate() {
            if v.is_empty() {
                continue;
            }
            let x = k as f64;
            let (q1, q2, q3) = (quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75));
            let (min, max) = (v[0], v[v.len() - 1]);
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
    fn quantiles_interpolate_between_order_statistics() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&x, 0.25), 2.0);
        assert_eq!(quantile(&x, 0.5), 3.0);
        assert_eq!(quantile(&[1.0, 2.0], 0.75), 1.75);
    }

    #[test]
    fn a_box_plot_is_written_with_its_counts() {
        let dir = std::env::temp_dir().join(format!("sacm-box-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("b.svg");
        plot_boxes(
            &[
                BoxGroup {
                    label: "a".into(),
                    values: vec![1.0, 2.0, 3.0, f64::NAN],
                },
                BoxGroup {
                    label: "b".into(),
                    values: vec![],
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
