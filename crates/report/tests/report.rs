//! Round trips, plot output and determinism on a synthetic tape (3 joints, 5 s at 1 kHz).

use std::fs;

use sacm_core::control::EventData;
use sacm_core::sim::tape::{EventRecord, Tape};
use sacm_report::{plot_run, write_csv, write_events_json, ReportError, FIGURES};

mod common;

use common::{columns, events, out_dir, synthetic_tape, synthetic_tape_of};

fn same_bits(a: f64, b: f64) -> bool {
    // All NaNs written as "NaN" read back as the canonical NaN.
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn csv_round_trip_is_bit_identical() {
    let tape = synthetic_tape();
    let path = out_dir("csv").join("tape.csv");
    write_csv(&tape, &path).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let names: Vec<&str> = tape.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(header, names);
    assert!(text.starts_with("t,q1,qd1,q_d1,qd_d1,e1,tau1,tau_cmd1,dist1,q2,"));
    let mut rows = 0;
    for (r, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), tape.columns.len());
        for (c, f) in tape.columns.iter().zip(fields) {
            let back: f64 = f.parse().unwrap();
            assert!(
                same_bits(back, c.values[r]),
                "{}[{r}]: {f} vs {:?}",
                c.name,
                c.values[r]
            );
        }
        rows += 1;
    }
    assert_eq!(rows, tape.len());
    assert!(text.ends_with('\n'));
}

#[cfg(feature = "parquet")]
#[test]
fn parquet_reads_back_with_same_names_units_and_values() {
    use arrow_array::{Array, Float64Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use sacm_report::write_parquet;

    let tape = synthetic_tape();
    let path = out_dir("parquet").join("tape.parquet");
    write_parquet(&tape, &path).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(fs::File::open(&path).unwrap()).unwrap();
    let schema = builder.schema().clone();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let expected: Vec<&str> = tape.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, expected);
    for (f, c) in schema.fields().iter().zip(&tape.columns) {
        assert_eq!(
            f.metadata().get("unit"),
            Some(&c.unit),
            "unit of {}",
            c.name
        );
    }
    assert_eq!(
        schema.metadata().get("joints").map(String::as_str),
        Some(r#"["base","shoulder","elbow"]"#)
    );
    let mut offset = 0;
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        for (j, c) in tape.columns.iter().enumerate() {
            let a = batch
                .column(j)
                .as_any()
                .downcast_ref::<Float64Array>()
                .unwrap();
            assert_eq!(a.null_count(), 0);
            for (r, v) in a.values().iter().enumerate() {
                assert_eq!(
                    v.to_bits(),
                    c.values[offset + r].to_bits(),
                    "{}[{}]",
                    c.name,
                    offset + r
                );
            }
        }
        offset += batch.num_rows();
    }
    assert_eq!(offset, tape.len());
}

#[test]
fn events_json_is_an_array_of_t_kind_detail() {
    let path = out_dir("events").join("events.json");
    let mut ev = events();
    ev.push(EventRecord {
        t: 2.5,
        kind: "saturation".into(),
        detail: "tau1 \"saturated\"".into(),
        data: EventData::None,
    });
    write_events_json(&ev, &path).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let arr = v.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    assert_eq!(arr[0]["t"], 1.0);
    assert_eq!(arr[0]["kind"], "payload");
    assert_eq!(arr[1]["detail"], "tau1 \"saturated\"");
    // Typed fields beside them, none for an event without.
    assert_eq!(arr[0]["change"], "attach");
    assert_eq!(arr[0]["mass"], 2.0);
    assert_eq!(arr[0]["body"], 1);
    assert_eq!(arr[1].as_object().unwrap().len(), 3);
    let first = text.find("\"t\"").unwrap();
    assert!(
        first < text.find("\"kind\"").unwrap()
            && text.find("\"kind\"").unwrap() < text.find("\"detail\"").unwrap()
    );
    write_events_json(&[], &path).unwrap();
    assert_eq!(fs::read_to_string(&path).unwrap(), "[]\n");
}

/// A long run's figures cost what its pixels do: a 10-minute tape's SVGs are within twice
/// a 24-s tape's (M4 decimation, and dense dashed lines drawn solid; before, the dashed
/// lines of a 10-minute run made its SVG 8 times larger).
#[test]
fn a_long_runs_plots_stay_about_the_size_of_a_short_runs() {
    let sizes = |steps: usize, name: &str| -> Vec<(String, usize)> {
        let dir = out_dir(name);
        plot_run(&synthetic_tape_of(steps), &events(), &dir, "run").unwrap();
        FIGURES
            .iter()
            .map(|f| {
                let p = dir.join(format!("{f}.svg"));
                (f.to_string(), fs::metadata(&p).unwrap().len() as usize)
            })
            .collect()
    };
    let short = sizes(24_000, "short");
    let long = sizes(600_000, "long");
    for ((f, s), (_, l)) in short.iter().zip(&long) {
        assert!(
            *l <= 2 * *s,
            "{f}: {l} bytes for 10 minutes against {s} for 24 s"
        );
    }
}

#[test]
fn plots_are_written_and_non_empty() {
    let tape = synthetic_tape();
    let dir = out_dir("plots");
    let paths = plot_run(&tape, &events(), &dir, "synthetic run").unwrap();
    let mut expected = Vec::new();
    for stem in FIGURES {
        expected.push(dir.join(format!("{stem}.svg")));
        expected.push(dir.join(format!("{stem}.png")));
    }
    assert_eq!(paths, expected);
    for p in &paths {
        let bytes = fs::read(p).unwrap();
        assert!(
            bytes.len() > 1000,
            "{} is only {} bytes",
            p.display(),
            bytes.len()
        );
        if p.extension().unwrap() == "png" {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.starts_with("<svg"));
            assert!(text.contains("time [s]"));
            assert!(text.contains("payload"), "event label in {}", p.display());
        }
    }
    let svg = fs::read_to_string(dir.join("torques.svg")).unwrap();
    assert!(svg.contains("torque [N m]") && svg.contains("tau_cmd3 (commanded)"));
    let svg = fs::read_to_string(dir.join("tip_path_error.svg")).unwrap();
    assert!(svg.contains("tip error [mm]"));
}

#[test]
fn plots_skip_missing_columns() {
    let full = synthetic_tape();
    let keep = |n: &str| n == "t" || n == "e1" || n == "e2" || n == "tau2";
    let tape = Tape {
        columns: full
            .columns
            .iter()
            .filter(|c| keep(&c.name))
            .cloned()
            .collect(),
        joints: vec![],
    };
    let dir = out_dir("partial");
    let paths = plot_run(&tape, &[], &dir, "").unwrap();
    let names: Vec<_> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "servo_errors.svg",
            "servo_errors.png",
            "torques.svg",
            "torques.png"
        ]
    );

    let no_t = Tape {
        columns: full
            .columns
            .iter()
            .filter(|c| c.name == "e1")
            .cloned()
            .collect(),
        joints: vec![],
    };
    let err = plot_run(&no_t, &[], &dir, "").unwrap_err();
    assert!(matches!(err, ReportError::InvalidTape { .. }), "{err}");
    assert!(
        plot_run(&Tape::with_columns(vec![], &columns(), 0), &[], &dir, "")
            .unwrap()
            .is_empty()
    );
}

#[test]
fn ragged_tape_is_rejected_with_its_path() {
    let mut tape = synthetic_tape();
    tape.columns[3].values.pop();
    let path = out_dir("ragged").join("tape.csv");
    let err = write_csv(&tape, &path).unwrap_err();
    assert!(matches!(err, ReportError::InvalidTape { .. }));
    assert_eq!(err.path(), path);
    assert!(err.to_string().contains("q_d1"), "{err}");
}

#[test]
fn io_error_names_the_path() {
    let path = out_dir("io").join("missing-dir").join("tape.csv");
    let err = write_csv(&synthetic_tape(), &path).unwrap_err();
    assert!(matches!(err, ReportError::Io { .. }));
    assert_eq!(err.path(), path);
    assert!(std::error::Error::source(&err).is_some());
}

#[test]
fn writing_twice_gives_identical_bytes() {
    let tape = synthetic_tape();
    let ev = events();
    let (a, b) = (out_dir("det-a"), out_dir("det-b"));
    for d in [&a, &b] {
        write_csv(&tape, d.join("tape.csv")).unwrap();
        #[cfg(feature = "parquet")]
        sacm_report::write_parquet(&tape, d.join("tape.parquet")).unwrap();
        write_events_json(&ev, d.join("events.json")).unwrap();
        plot_run(&tape, &ev, d, "synthetic run").unwrap();
    }
    let mut files: Vec<_> = fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    files.sort();
    let parquet = usize::from(cfg!(feature = "parquet"));
    assert_eq!(files.len(), 2 + parquet + 2 * FIGURES.len());
    for f in files {
        assert!(
            fs::read(a.join(&f)).unwrap() == fs::read(b.join(&f)).unwrap(),
            "{f:?} differs"
        );
    }
}
