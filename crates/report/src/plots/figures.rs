//! The per-figure content: which tape columns each figure draws, with their labels and units.

use super::series::{Figure, Panel, Series};
use super::stream::Decimated;
use super::{DESIRED, MEASURED};

/// Number of joints: the tape's joint names, or the highest `i` with a per-joint column.
fn joint_count(tape: &Decimated) -> usize {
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

fn unit_of<'a>(tape: &'a Decimated, name: &str) -> &'a str {
    tape.columns
        .iter()
        .find(|c| c.0 == name)
        .map_or("", |c| c.1.as_str())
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

fn joint_caption(tape: &Decimated, i: usize) -> String {
    match tape.joints.get(i - 1) {
        Some(name) if !name.is_empty() => format!("joint {i} ({name})"),
        _ => format!("joint {i}"),
    }
}

/// Whether a figure draws the column `name` (the others are not kept for the figures).
pub(super) fn drawn(name: &str) -> bool {
    let joint = |p: &str| {
        name.strip_prefix(p)
            .is_some_and(|i| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()))
    };
    ["q", "q_d", "e", "tau", "tau_cmd"].iter().any(|p| joint(p))
        || name.starts_with("hat_")
        || name.starts_with("true_")
        || [
            "tip_error",
            "mode",
            "blend",
            "detect_signal",
            "detect_threshold",
        ]
        .contains(&name)
}

/// The figures that the tape has data for, with their decimated series.
pub(super) fn figures(tape: &Decimated, title: &str) -> Vec<Figure> {
    let n = joint_count(tape);
    let series = |name: &str, label: String, color, dashed| {
        tape.column(name).map(|runs| Series {
            label,
            runs: runs.to_vec(),
            color,
            dashed,
            dense: super::series::dense(tape.samples),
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
        for (col, unit) in &tape.columns {
            let Some(name) = col.strip_prefix("hat_") else {
                continue;
            };
            if unit != wanted || est_panels.len() >= 4 {
                continue;
            }
            let s: Vec<Series> = [
                series(col, format!("{name} (estimate)"), MEASURED, false),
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
                y_desc: format!("{name} [{unit}]"),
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
