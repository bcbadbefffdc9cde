//! The online metrics on a small synthetic tape with hand-computed answers.

use super::*;
use crate::control::PlantChange;

/// 20 rows, `T` = 0.1 s: a tip error that leaves its band after an event at 1.0 s and
/// comes back at 1.4 s; two estimated masses, `b`'s truth stepping from 0 to 10 kg at 1.0 s.
fn tape() -> (Tape, Vec<EventRecord>) {
    let names = ["t", "tip_error", "e1", "hat_a", "true_a", "hat_b", "true_b"];
    let units = ["s", "mm", "rad", "kg", "kg", "kg", "kg"];
    let cols: Vec<(String, String)> = names
        .iter()
        .zip(units)
        .map(|(n, u)| (n.to_string(), u.to_string()))
        .collect();
    let mut tape = Tape::with_columns(vec!["j1".into()], &cols, 20);
    for k in 0..20 {
        let t = k as f64 * 0.1;
        let tip = if (10..14).contains(&k) { 3.0 } else { 1.0 };
        // `a` is exact from row 5 on but for 1.08 kg at rows 6-8: outside the band of the
        // truths then (5 % of 1 kg), inside the one after b's step (1 % of 10 kg).
        let hat_a = match k {
            0..=4 => 2.0,
            6..=8 => 1.08,
            _ => 1.0,
        };
        let (hat_b, true_b) = match k {
            0..=9 => (0.0, 0.0),
            10..=14 => (5.0, 10.0),
            _ => (10.0, 10.0),
        };
        tape.push_row(&[t, tip, 0.01 * k as f64, hat_a, 1.0, hat_b, true_b]);
    }
    let event = EventRecord {
        t: 1.0,
        kind: "payload-attach".into(),
        detail: String::new(),
        data: EventData::Plant(PlantChange::Attach {
            body: 0,
            mass: 10.0,
        }),
    };
    (tape, vec![event])
}

fn cfg() -> MetricsConfig {
    MetricsConfig {
        pre_window: 0.3,
        steady_window: 0.5,
        ..MetricsConfig::default()
    }
}

#[test]
fn identification_is_judged_against_the_truths_in_force() {
    let (tape, events) = tape();
    let s = super::super::metrics::summarize(&tape, &events, &[], 0.1, &cfg());
    let a = &s.identification[0];
    // Outside at rows 6-8 (band 0.05 kg before b's step): in for good from row 9.
    assert_eq!(a.truth_changed_at, 0.0);
    assert!((a.time.unwrap() - 0.9).abs() < 1e-12, "{a:?}");
    // The band reported is the last instant's: 1 % of b's 10 kg.
    assert!((a.band - 0.1).abs() < 1e-12);
    let b = &s.identification[1];
    assert_eq!(b.truth_changed_at, 1.0);
    assert!((b.time.unwrap() - 0.5).abs() < 1e-12, "{b:?}");
    assert_eq!((b.estimate, b.truth), (10.0, 10.0));
}

#[test]
fn an_event_window_reads_its_baseline_before_and_its_return_after() {
    let (tape, events) = tape();
    let s = super::super::metrics::summarize(&tape, &events, &[], 0.1, &cfg());
    let e = &s.events[0];
    // Baseline over [0.7, 1.0): 1 mm; band 1.5 mm; outside at rows 10-13, back at 1.4 s.
    assert_eq!(e.baseline_mm, 1.0);
    assert_eq!(e.band_mm, 1.5);
    assert_eq!(e.max_deviation_mm, 2.0);
    assert!((e.reconverge_time.unwrap() - 0.4).abs() < 1e-12);
    // e1 grows by 0.01 a row: the largest deviation from its pre-event mean (0.08) at
    // the last row (0.19).
    assert!((e.joint_max_deviation[0] - 0.11).abs() < 1e-12);
    // Steady state: the last 0.5 s (rows 15-19), tip error 1 mm throughout.
    assert_eq!(s.steady_tip_error_mean_mm, 1.0);
    assert!((s.steady_joint_error_mean_abs[0] - 0.17).abs() < 1e-12);
    assert_eq!(s.rows, 20);
    // Four rows of 3 mm and sixteen of 1 mm.
    assert!((s.tip_error_rms_mm - (52.0f64 / 20.0).sqrt()).abs() < 1e-12);
}
