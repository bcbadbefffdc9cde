//! Draws the figures of a synthetic run: `cargo run -p sacm-report --example synthetic -- OUT_DIR`.
use sacm_core::sim::tape::{EventRecord, Tape};

const N_JOINTS: usize = 3;

fn columns() -> Vec<(String, String)> {
    let mut c = vec![("t".to_string(), "s".to_string())];
    for i in 1..=N_JOINTS {
        for (p, u) in [
            ("q", "rad"),
            ("qd", "rad/s"),
            ("q_d", "rad"),
            ("qd_d", "rad/s"),
            ("e", "rad"),
            ("tau", "N m"),
            ("tau_cmd", "N m"),
            ("dist", "N m"),
        ] {
            c.push((format!("{p}{i}"), u.to_string()));
        }
    }
    for (n, u) in [
        ("tip_x", "m"),
        ("tip_y", "m"),
        ("tip_z", "m"),
        ("tip_d_x", "m"),
        ("tip_d_y", "m"),
        ("tip_d_z", "m"),
        ("tip_error", "mm"),
        ("mode", ""),
    ] {
        c.push((n.to_string(), u.to_string()));
    }
    c
}

/// `seconds` of sinusoidal tracking at 1 kHz with a disturbance from t = 1 s, plus awkward values for round trips.
fn synthetic_tape(seconds: usize) -> Tape {
    let cols = columns();
    let steps = seconds * 1000;
    let mut tape = Tape::with_columns(
        vec!["base".into(), "shoulder".into(), "elbow".into()],
        &cols,
        steps + 1,
    );
    let mut row = Vec::with_capacity(cols.len());
    for k in 0..=steps {
        let t = k as f64 * 1e-3;
        row.clear();
        row.push(t);
        let kick = if t >= 1.0 {
            (-(t - 1.0) * 3.0).exp()
        } else {
            0.0
        };
        for i in 1..=N_JOINTS {
            let w = 0.8 * i as f64;
            let a = 0.5 / i as f64;
            let q_d = a * (w * t).sin();
            let qd_d = a * w * (w * t).cos();
            let e = 0.02 * kick * (9.0 * t).sin() + 1e-3 * (-t).exp() * (i as f64);
            let q = q_d - e;
            let tau_cmd = 4.0 * (w * t + 0.3).sin() + 6.0 * kick / i as f64;
            let tau = tau_cmd.clamp(-4.5, 4.5);
            row.extend_from_slice(&[q, qd_d * 0.99, q_d, qd_d, e, tau, tau_cmd, 2.0 * kick]);
        }
        let (x, y) = (0.4 + 0.1 * (0.8 * t).cos(), 0.1 * (0.8 * t).sin());
        let err_mm = 1e3 * (0.004 * kick + 0.0005 * (-t).exp());
        row.extend_from_slice(&[x, y, 0.3, x + err_mm * 1e-3, y, 0.3, err_mm]);
        row.push(if t >= 1.0 { 1.0 } else { 0.0 });
        tape.push_row(&row);
    }
    tape
}

fn events() -> Vec<EventRecord> {
    vec![EventRecord {
        t: 1.0,
        kind: "payload".into(),
        detail: "payload of 2 kg attached to the elbow".into(),
    }]
}

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "synthetic-report".into());
    let seconds = std::env::args()
        .nth(2)
        .map_or(5, |s| s.parse().expect("seconds"));
    let tape = synthetic_tape(seconds);
    let mut events = events();
    if seconds > 5 {
        for (t, kind) in [
            (1.3, "saturation onset"),
            (20.0, "switch to estimator 2"),
            (45.0, "stop"),
        ] {
            events.push(EventRecord {
                t,
                kind: kind.into(),
                detail: String::new(),
            });
        }
    }
    let t0 = std::time::Instant::now();
    sacm_report::write_csv(&tape, format!("{dir}.csv")).unwrap();
    #[cfg(feature = "parquet")]
    sacm_report::write_parquet(&tape, format!("{dir}.parquet")).unwrap();
    eprintln!("writers: {:?}", t0.elapsed());
    let t0 = std::time::Instant::now();
    for p in sacm_report::plot_run(&tape, &events, &dir, "synthetic run").unwrap() {
        println!("{}", p.display());
    }
    eprintln!("plots: {:?}", t0.elapsed());
}
