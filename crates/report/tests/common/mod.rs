//! The synthetic tape of the report tests (3 joints at 1 kHz) and their helpers.
#![allow(dead_code)]

use std::fs;
use std::path::PathBuf;

use sacm_core::control::{EventData, PlantChange};
use sacm_core::sim::tape::{EventRecord, Tape};

pub const N_JOINTS: usize = 3;

pub fn columns() -> Vec<(String, String)> {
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
        ("hat_link3.m", "kg"),
        ("true_link3.m", "kg"),
    ] {
        c.push((n.to_string(), u.to_string()));
    }
    c
}

/// Sinusoidal tracking with a disturbance from t = 1 s, plus awkward values for round trips.
pub fn synthetic_tape() -> Tape {
    synthetic_tape_of(5000)
}

/// The same over `steps` milliseconds.
pub fn synthetic_tape_of(steps: usize) -> Tape {
    let cols = columns();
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
        // A payload estimate converging to a step of the truth at t = 1 s.
        let truth = if t >= 1.0 { 5.0 } else { 10.0 };
        row.push(truth + 5.0 * kick);
        row.push(truth);
        tape.push_row(&row);
    }
    // Values whose text form is awkward: they must still round-trip bit for bit.
    let e1 = tape.index("e1").unwrap();
    let v = &mut tape.columns[e1].values;
    v[10] = 1.0 / 3.0;
    v[11] = -0.0;
    v[12] = 1e-300;
    v[13] = f64::MAX;
    v[14] = f64::MIN_POSITIVE / 4.0; // subnormal
    v[15] = 5e-324;
    v[16] = f64::NAN;
    v[17] = f64::INFINITY;
    v[18] = f64::NEG_INFINITY;
    v[19] = 0.1 + 0.2;
    tape
}

pub fn events() -> Vec<EventRecord> {
    vec![EventRecord {
        t: 1.0,
        kind: "payload".into(),
        detail: "payload of 2 kg attached to the elbow".into(),
        data: EventData::Plant(PlantChange::Attach { body: 1, mass: 2.0 }),
    }]
}

pub fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("sacm-report")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every column of a Parquet file (all `Float64`) and its schema metadata.
pub fn read_parquet(
    path: &std::path::Path,
) -> (Vec<Vec<f64>>, std::collections::HashMap<String, String>) {
    use arrow_array::Float64Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let builder = ParquetRecordBatchReaderBuilder::try_new(fs::File::open(path).unwrap()).unwrap();
    let meta = builder.schema().metadata().clone();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); builder.schema().fields().len()];
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        for (j, c) in cols.iter_mut().enumerate() {
            let a = batch
                .column(j)
                .as_any()
                .downcast_ref::<Float64Array>()
                .unwrap();
            c.extend_from_slice(a.values());
        }
    }
    (cols, meta.into())
}
