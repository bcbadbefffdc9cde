//! Axis ticks, legend placement and figure sizes.

use plotters::prelude::*;

use super::series::{Figure, Panel};
use super::{PANEL_HEIGHT, SINGLE_PANEL_HEIGHT, TITLE_HEIGHT, WIDTH, Y_LABEL_AREA};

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
pub(super) fn tick_formatter((lo, hi): (f64, f64), ticks: usize) -> impl Fn(&f64) -> String {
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
pub(super) fn legend_position(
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

pub(super) fn figure_size(fig: &Figure, scale: u32) -> (u32, u32) {
    let panels = if fig.panels.len() == 1 && fig.panels[0].caption.is_empty() {
        SINGLE_PANEL_HEIGHT
    } else {
        PANEL_HEIGHT * fig.panels.len() as u32
    };
    (WIDTH * scale, (TITLE_HEIGHT + panels) * scale)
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
}
