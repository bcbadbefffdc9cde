//! Issue "Monte Carlo and long runs": a run streamed through sinks (metrics, the payload's
//! row, the files) gives what the kept run gives, and the metrics do not depend on how the
//! rows are cut into chunks.

use sacm_core::sim::metrics::{summarize, MetricsAccumulator};
use sacm_core::sim::tape::RowSink;
use sacm_io::resolve::resolve;
use sacm_io::run_summary::{run_resolved, run_resolved_with};
use sacm_io::scenario::load_scenario;

/// The thesis cycle with a disturbance and two faults: plant events, switches, estimates,
/// the guard's safe mode and the faults' windows all in one run.
fn sets() -> Vec<String> {
    [
        "disturbance.amplitude_percent=5.0",
        "seed=7",
        "fault=[{kind=\"spike\",t=5.0,duration=0.1,magnitude=0.3,joint=2},{kind=\"nan\",t=12.0,duration=0.1}]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[test]
fn a_streamed_run_summarises_as_the_kept_run() {
    let s = load_scenario("switching-cycle", &sets()).unwrap();
    let kept = run_resolved(&mut resolve(&s).unwrap(), &mut |_| {}).unwrap();
    assert!(kept.output.stop.is_horizon());
    let sw = kept.summary.switching.as_ref().unwrap();
    assert!(sw.to_pd >= 2 && !kept.summary.faults.is_empty());
    assert!(!kept.summary.identification.is_empty() && kept.summary.events.len() == 2);
    // A sink that counts what passes.
    struct Count(usize, usize);
    impl RowSink for Count {
        fn rows(
            &mut self,
            _: &sacm_core::sim::tape::Tape,
            rows: std::ops::Range<usize>,
            _: &[sacm_core::sim::tape::EventRecord],
        ) {
            self.0 += rows.len();
            self.1 = self.1.max(rows.len());
        }
    }
    let mut count = Count(0, 0);
    let streamed =
        run_resolved_with(&mut resolve(&s).unwrap(), &mut |_| {}, &mut count, false).unwrap();
    assert_eq!(streamed.json, kept.json, "summary.json");
    assert_eq!(streamed.summary, kept.summary);
    // (Debug: a switch's `limit` may be NaN.)
    assert_eq!(
        format!("{:?}", streamed.output.events),
        format!("{:?}", kept.output.events)
    );
    assert!(
        streamed.output.tape.is_empty(),
        "the streamed tape is not kept"
    );
    assert_eq!(count.0, kept.output.tape.len(), "every row passed the sink");
    assert!(count.1 <= sacm_core::sim::runner::STREAM_ROWS);
    // The payload's row read as the rows pass is the kept tape's.
    assert_eq!(
        streamed.payload.as_ref().map(|p| p.t),
        kept.payload.as_ref().map(|p| p.t)
    );
}

#[test]
fn the_metrics_do_not_depend_on_the_chunks() {
    let s = load_scenario("switching-cycle", &sets()).unwrap();
    let mut r = resolve(&s).unwrap();
    let out = r.simulation.run(&mut |_| {});
    let whole = summarize(
        &out.tape,
        &out.events,
        &out.saturated_steps,
        out.control_period,
        &r.metrics,
    );
    for chunk in [1, 37, 4096] {
        let mut acc = MetricsAccumulator::new(r.metrics.clone(), out.control_period);
        let n = out.tape.len();
        // Each chunk sees only the events recorded by its last row, as in a run.
        for start in (0..n).step_by(chunk) {
            let end = (start + chunk).min(n);
            let t_end = out.tape.column("t").unwrap()[end - 1];
            let k = out.events.partition_point(|e| e.t <= t_end);
            acc.rows(&out.tape, start..end, &out.events[..k]);
        }
        assert_eq!(
            acc.finish(&out.events, &out.saturated_steps),
            whole,
            "chunks of {chunk}"
        );
    }
}

/// A run that ends inside a fault (its end never recorded): the fault's window runs to the
/// last row, streamed or kept.
#[test]
fn a_run_ending_inside_a_fault_is_summarised_alike() {
    let mut sets = sets();
    sets[2] = "fault=[{kind=\"nan\",t=23.9,duration=1.0}]".into();
    let s = load_scenario("switching-cycle", &sets).unwrap();
    let kept = run_resolved(&mut resolve(&s).unwrap(), &mut |_| {}).unwrap();
    let streamed =
        run_resolved_with(&mut resolve(&s).unwrap(), &mut |_| {}, &mut (), false).unwrap();
    assert_eq!(streamed.json, kept.json);
    let nan = kept
        .summary
        .faults
        .iter()
        .find(|f| f.kind == "nan")
        .unwrap();
    assert_eq!(nan.end, 24.0, "the run's end");
    assert!(nan.safe_mode_s > 0.0);
}
