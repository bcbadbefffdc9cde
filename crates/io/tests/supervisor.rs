//! The switching supervisor, by behaviour: the full cycle of Figure 3.2 on several seeds,
//! no false switch under disturbance alone, dwell and hysteresis, continuous torque at the
//! hand-over, the thesis criterion selectable, the PUMA 560 cycle.

use sacm_core::control::{EventData, Mode};
use sacm_core::sim::metrics::{summarize, Summary};
use sacm_core::sim::RunOutput;
use sacm_io::resolve::resolve;
use sacm_io::scenario::load_scenario;

fn run(name: &str, sets: &[&str]) -> (RunOutput, Summary) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = load_scenario(name, &sets).unwrap();
    let mut r = resolve(&s).unwrap();
    let out = r.simulation.run(&mut |_| {});
    assert!(
        out.stop.is_horizon(),
        "{name} {sets:?}: {}",
        out.stop.describe()
    );
    let sum = summarize(
        &out.tape,
        &out.events,
        &out.saturated_steps,
        out.control_period,
        &r.metrics,
    );
    (out, sum)
}

/// Stated bounds of the cycle: detection within 100 ms of each payload change, back in
/// adaptive mode within 5 s.
const DETECTION_BOUND: f64 = 0.1;
const RETURN_BOUND: f64 = 5.0;

/// Every change of a cycle detected within `DETECTION_BOUND` and followed by a return to
/// adaptive mode within `RETURN_BOUND`, no false alarm, after a first switch to adaptive.
fn assert_cycle_within_bounds(label: &str, s: &Summary, changes: usize) {
    let sw = s
        .switching
        .as_ref()
        .expect("a supervisor run has switching metrics");
    assert!(sw.first_adaptive_at.is_some(), "{label}: never left PD");
    assert_eq!(sw.false_alarms, 0, "{label}: {sw:?}");
    assert_eq!(sw.changes.len(), changes, "{label}: {sw:?}");
    for c in &sw.changes {
        let d = c.detection_delay.unwrap_or(f64::INFINITY);
        let b = c.back_to_adaptive_after.unwrap_or(f64::INFINITY);
        println!(
            "{label}: change at {} s detected after {d:.3} s, back after {b:.3} s",
            c.t
        );
        assert!(d <= DETECTION_BOUND, "{label}: {c:?}");
        assert!(b <= RETURN_BOUND, "{label}: {c:?}");
    }
}

#[test]
fn full_cycle_detects_every_change_and_returns_on_several_seeds() {
    for seed in 1..=4 {
        let (_, s) = run("switching-cycle", &[&format!("seed={seed}")]);
        assert_cycle_within_bounds(&format!("seed {seed}"), &s, 2);
    }
}

#[test]
fn no_false_switch_under_disturbance_alone() {
    // The same cycle without payload changes: one switch to adaptive, then none.
    for seed in 1..=3 {
        let (out, s) = run(
            "switching-cycle",
            &[
                &format!("seed={seed}"),
                "event=[]",
                "disturbance.amplitude_percent=5",
            ],
        );
        let sw = s.switching.unwrap();
        assert_eq!(sw.to_adaptive, 1, "seed {seed}: {:?}", out.events);
        assert_eq!(sw.to_pd, 0, "seed {seed}: {:?}", out.events);
    }
}

#[test]
fn dwell_and_hysteresis_hold() {
    let (out, _) = run("switching-cycle", &[]);
    let sw: Vec<(f64, bool)> = out
        .events
        .iter()
        .filter_map(|e| match e.data {
            EventData::Switch { to, .. } => Some((e.t, to == Mode::Pd)),
            _ => None,
        })
        .collect();
    assert!(sw.len() >= 4);
    for w in sw.windows(2) {
        // Modes alternate, and each lasts at least its dwell (PD 2 s, adaptive 1 s).
        assert_ne!(w[0].1, w[1].1);
        let dwell = if w[0].1 { 2.0 } else { 1.0 };
        assert!(w[1].0 - w[0].0 >= dwell - 1e-9, "{w:?}");
    }
    // The first switch waits for the PD dwell too.
    assert!(sw[0].0 >= 2.0);
}

#[test]
fn hand_over_keeps_the_torque_continuous() {
    let (out, _) = run("switching-cycle", &[]);
    let t = out.tape.column("t").unwrap();
    let mode = out.tape.column("mode").unwrap();
    for j in 1..=3 {
        let tau = out.tape.column(&format!("tau_cmd{j}")).unwrap();
        // Largest step of the torque away from switches, and at them.
        let steps: Vec<(f64, bool)> = (1..t.len())
            .map(|k| {
                let near =
                    (k.saturating_sub(2)..(k + 60).min(t.len())).any(|m| mode[m] != mode[k - 1]);
                ((tau[k] - tau[k - 1]).abs(), near)
            })
            .collect();
        let away = steps
            .iter()
            .filter(|s| !s.1)
            .map(|s| s.0)
            .fold(0.0, f64::max);
        let at = steps
            .iter()
            .filter(|s| s.1)
            .map(|s| s.0)
            .fold(0.0, f64::max);
        println!("joint {j}: largest torque step {away:.2} N m away from switches, {at:.2} N m within 60 ms after");
        assert!(at <= 2.0 * away, "joint {j}: {at} vs {away}");
    }
}

#[test]
fn without_blending_the_hand_over_jumps() {
    // The blend is what keeps the torque continuous: without it the switch steps.
    let (a, _) = run("switching-cycle", &["controller.blend=0"]);
    let (b, _) = run("switching-cycle", &[]);
    let jump = |out: &RunOutput| {
        let mode = out.tape.column("mode").unwrap();
        let tau = out.tape.column("tau_cmd2").unwrap();
        (1..mode.len())
            .filter(|&k| mode[k] != mode[k - 1])
            .map(|k| (tau[k + 1] - tau[k]).abs().max((tau[k] - tau[k - 1]).abs()))
            .fold(0.0, f64::max)
    };
    println!(
        "largest torque step at a switch: blend 0 -> {:.2} N m, 50 ms -> {:.2} N m",
        jump(&a),
        jump(&b)
    );
    assert!(jump(&b) < jump(&a));
}

#[test]
fn thesis_criterion_is_selectable_and_recorded() {
    let (out, s) = run(
        "switching-cycle",
        &["controller.switch_back.criterion=\"thesis\""],
    );
    let sw = s.switching.unwrap();
    println!("thesis criterion: {sw:?}");
    for e in &out.events {
        if let EventData::Switch {
            to: Mode::Adaptive,
            criterion,
            ..
        } = e.data
        {
            assert_eq!(criterion, "thesis-5.34", "{}", e.detail);
        }
    }
}

#[test]
fn stays_bounded_in_pd_at_200_percent_disturbance() {
    let (out, s) = run(
        "switching-cycle",
        &[
            "disturbance.amplitude_percent=200",
            "controller.switch_back.disturbance_bound=[1300.0, 1300.0, 250.0]",
            "duration=12",
            "event=[{kind = \"payload\", t = 8.0, m = 25.0, e = 0.2}]",
        ],
    );
    let sw = s.switching.unwrap();
    println!("200 %: {sw:?}, tip error max {:.2} mm", s.tip_error_max_mm);
    assert!(out.stop.is_horizon());
    assert_eq!(sw.to_adaptive, 0, "{:?}", out.events);
}

#[test]
fn at_200_percent_the_thesis_criterion_allows_the_switch_and_the_bound_refuses_it() {
    // With the estimator's gates opened, only the criterion decides.
    let sets = |c: &str| {
        vec![
            "disturbance.amplitude_percent=200".to_string(),
            "controller.switch_back.disturbance_bound=[1200.0, 800.0, 120.0]".to_string(),
            "controller.switch_back.tolerance=1e6".to_string(),
            // The tolerance opens the parameter test (the built-in's covariance test has none).
            "controller.switch_back.stationarity=\"parameters\"".to_string(),
            "controller.switch_back.residual_factor=1e9".to_string(),
            format!("controller.switch_back.criterion=\"{c}\""),
            "duration=12".to_string(),
            "event=[]".to_string(),
        ]
    };
    let mut tip = Vec::new();
    for c in ["thesis", "ultimate-bound"] {
        let owned = sets(c);
        let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
        let (_, sum) = run("switching-cycle", &refs);
        let sw = sum.switching.unwrap();
        println!(
            "{c}: {} switches to adaptive, tip error RMS {:.1} mm",
            sw.to_adaptive, sum.tip_error_rms_mm
        );
        tip.push((sw.to_adaptive, sum.tip_error_rms_mm));
    }
    // At least once: with the 8 ms detection window the disturbance then sends it back to
    // PD, and Eq. 5.34 lets it switch again (twice; once with the 50 ms window).
    assert!(tip[0].0 >= 1, "Eq. 5.34 lets the arm switch: {tip:?}");
    assert_eq!(tip[1].0, 0, "the ultimate bound keeps it in PD");
    assert!(tip[0].1 > 3.0 * tip[1].1, "{tip:?}");
}

/// Tip error RMS over the 2 s after each switch to adaptive mode, mm.
fn rms_after_switches(out: &RunOutput) -> f64 {
    let mode = out.tape.column("mode").unwrap();
    let tip = out.tape.column("tip_error").unwrap();
    let mut acc = (0.0, 0usize);
    for k in (1..mode.len()).filter(|&k| mode[k] == 1.0 && mode[k - 1] == 0.0) {
        for j in k..(k + 2000).min(mode.len()) {
            if mode[j] == 1.0 {
                acc.0 += tip[j] * tip[j];
                acc.1 += 1;
            }
        }
    }
    (acc.0 / acc.1 as f64).sqrt()
}

#[test]
fn identification_phase_tracks_better_after_the_switch_than_the_direct_switch() {
    for seed in 1..=3 {
        let s = format!("seed={seed}");
        let (direct, _) = run(
            "switching-cycle",
            &[
                &s,
                "controller.identification={duration = 0.0, gain_scale = 1.0}",
            ],
        );
        let (phase, _) = run("switching-cycle", &[&s]);
        let (a, b) = (rms_after_switches(&direct), rms_after_switches(&phase));
        println!("seed {seed}: 2 s after each switch, tip RMS {a:.3} mm direct, {b:.3} mm with the identification phase");
        assert!(b < a, "seed {seed}");
    }
}

#[test]
fn a_change_inside_the_adaptive_dwell_is_detected_at_its_end() {
    // seed 1 enters adaptive mode at about 3.9 s; the grasp comes 0.5 s later, inside the
    // 1 s minimum dwell. The detector is armed at the switch, so the alarm waits for the
    // dwell's end instead of being learnt into the baseline.
    let (out, s) = run(
        "switching-cycle",
        &[
            "event=[{kind = \"payload\", t = 4.4, m = 25.0, e = 0.2}]",
            "duration=14",
        ],
    );
    let sw = s.switching.unwrap();
    let first = sw.first_adaptive_at.unwrap();
    assert!(
        first < 4.4 && 4.4 - first < 1.0,
        "first switch at {first}: {:?}",
        out.events
    );
    let d = sw.changes[0].detection_delay.expect("detected");
    println!(
        "change at 4.4 s, {:.2} s into the dwell: detected after {d:.3} s",
        4.4 - first
    );
    assert!(d <= first + 1.0 - 4.4 + 0.01, "{d}");
    assert!(sw.changes[0].back_to_adaptive_after.is_some());
}

/// The whitened residual (each row over its own quiet level) is an alternative signal: on the
/// thesis arm it detects both changes of the cycle within the stated bounds as the plain one.
#[test]
fn normalized_residual_detects_the_cycle_changes() {
    let (_, s) = run(
        "switching-cycle",
        &["controller.detection.signal=\"normalized-residual\""],
    );
    assert_cycle_within_bounds("normalized residual", &s, 2);
}

/// The PUMA 560 cycle with its motors' armature, on several seeds: the drop at 8 s and the
/// grasp at 16 s are both detected and the arm returns to adaptive mode within the stated
/// bounds. (With the plain residual the composite law absorbed the drop undetected; with the
/// reversal mask off, see below, joint 1's Coulomb friction at its velocity reversals raises
/// false alarms.)
#[test]
fn puma560_cycle_detects_the_drop_and_the_grasp_on_several_seeds() {
    for seed in 1..=3 {
        let (_, s) = run("switching-cycle-puma", &[&format!("seed={seed}")]);
        assert_cycle_within_bounds(&format!("seed {seed}"), &s, 2);
        assert!(
            s.tip_error_max_mm < 20.0,
            "seed {seed}: tip error {} mm",
            s.tip_error_max_mm
        );
    }
}

/// The reference residual's floor follows the derived precision (2 % of the payload the arm
/// is sized for), not the built-in's coarse stationarity tolerance: the PUMA's drop is
/// detected sooner than with the floor at that tolerance, with no false alarm either way.
#[test]
fn the_detection_floor_follows_the_derived_precision_not_the_stationarity_tolerance() {
    let delays = |sets: &[&str]| {
        let (_, s) = run("switching-cycle-puma", sets);
        let sw = s.switching.expect("a supervised run");
        assert_eq!(sw.false_alarms, 0, "{sets:?}");
        sw.changes
            .iter()
            .map(|c| c.detection_delay.expect("detected"))
            .collect::<Vec<_>>()
    };
    let derived = delays(&[]);
    let coarse =
        delays(&["controller.detection.floor_tolerance={kg=0.3,kg_m=0.1,kg_m2=0.5,friction=2.0}"]);
    for (d, c) in derived.iter().zip(&coarse) {
        assert!(d < c, "derived floor {d} s, coarse floor {c} s");
    }
}

/// With realistic sensors (17-bit encoders, velocity differentiated and filtered at 100 Hz)
/// the PUMA cycle still detects both changes without a false alarm.
#[test]
fn puma560_cycle_with_realistic_sensors_detects_both_changes() {
    let sensors = "sensors={kind=\"realistic\",counts_per_rev=131072.0,velocity_cutoff_hz=100.0}";
    let (_, s) = run("switching-cycle-puma", &[sensors]);
    assert_cycle_within_bounds("realistic sensors", &s, 2);
    let (_, quiet) = run("switching-cycle-puma", &[sensors, "event=[]"]);
    assert_eq!(quiet.switching.unwrap().to_pd, 0);
}

#[test]
fn puma560_no_false_switch_under_disturbance_alone() {
    for seed in 1..=3 {
        let (out, s) = run(
            "switching-cycle-puma",
            &[&format!("seed={seed}"), "event=[]"],
        );
        let sw = s.switching.unwrap();
        assert_eq!(sw.to_adaptive, 1, "seed {seed}: {:?}", out.events);
        assert_eq!(sw.to_pd, 0, "seed {seed}: {:?}", out.events);
    }
}

/// The Slotine-Li family compensates Coulomb friction on the reference velocity
/// `c sign(qd_r)`, which is dissipative on `s` and does not flip with the measured velocity's
/// sign at a reversal: on the disturbance-only PUMA run it raised 4 false alarms in 24 s with
/// `sign(qd)` and the reversal mask off; now none, with the mask off as with it on. Measured
/// with the 50 ms window it was found with: the derived 8 ms window (docs/SUPERVISOR.md) sees
/// the estimator's own rows at a reversal (friction on the measured velocity), 2 false alarms
/// on seed 1 with the mask off, none with it on (`puma560_no_false_switch_under_disturbance_alone`).
#[test]
fn reference_velocity_friction_raises_no_false_alarm_at_the_pumas_reversals() {
    for seed in [1, 2] {
        let (_, s) = run(
            "switching-cycle-puma",
            &[
                &format!("seed={seed}"),
                "event=[]",
                "controller.detection.window=0.05",
                "controller.detection.reversal_speed=0",
            ],
        );
        let sw = s.switching.unwrap();
        assert_eq!(sw.to_pd, 0, "seed {seed}: {sw:?}");
    }
}

/// The thesis's algorithms on the PUMA 560 run to the end. With the Toolbox's masses
/// (links 4 and 5: 0.82 and 0.34 kg) Eq. 5.34 never lets the arm leave PD; with the masses
/// once shifted by one link it handed the thesis law an estimate whose `H_hat` was not
/// positive definite, which stopped the run at 17.84 s until the law's guard kept the last
/// valid estimate (that guard is tested directly in crates/core/tests/embedding.rs,
/// `a_handed_over_estimate_with_indefinite_inertia_is_guarded`).
#[test]
fn the_faithful_puma_cycle_runs_to_the_end() {
    let (out, s) = run("cycle-puma/faithful", &[]);
    assert!(s.switching.is_some(), "{:?}", out.events);
    assert!(out.tape.len() > 20_000);
}

/// A `Simulation` leaves itself as it found it: the events' changes to the plant, the
/// sensors' and the disturbance's generators, the controller's state and the trajectory are
/// restored, so running it again gives bit-identical output.
#[test]
fn a_simulation_run_twice_gives_identical_outputs() {
    let realistic = "sensors={kind=\"realistic\",counts_per_rev=131072.0,velocity_cutoff_hz=100.0}";
    for (name, sets) in [
        (
            "switching-cycle",
            vec![realistic, "disturbance.amplitude_percent=5"],
        ),
        ("switching-cycle-puma", vec![]),
        ("ct-payload-drop", vec![]),
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = load_scenario(name, &sets).unwrap();
        let mut r = resolve(&s).unwrap();
        let a = r.simulation.run(&mut |_| {});
        let b = r.simulation.run(&mut |_| {});
        assert!(a.stop.is_horizon(), "{name}: {}", a.stop.describe());
        // Compared as text: a switch's values include NaN where one does not apply.
        assert_eq!(
            format!("{:?}", a.events),
            format!("{:?}", b.events),
            "{name}"
        );
        assert_eq!(a.tape.columns.len(), b.tape.columns.len());
        for (ca, cb) in a.tape.columns.iter().zip(&b.tape.columns) {
            let same = ca.values.len() == cb.values.len()
                && ca
                    .values
                    .iter()
                    .zip(&cb.values)
                    .all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "{name}: column {} differs on the second run", ca.name);
        }
    }
}
