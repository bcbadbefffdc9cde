//! Scenario files: built-ins resolve and run; bad input names the field and value.

use sacm_io::resolve::resolve;
use sacm_io::scenario::LawKind;
use sacm_io::scenario::{load_scenario, parse_scenario, BUILTIN_SCENARIOS};

const BASE: &str = r#"
name = "t"
duration = 1.0
[model]
name = "thesis-arm-4.79"
[controller]
kind = "computed-torque"
lambda = [10.0, 10.0, 10.0]
[trajectory]
kind = "harmonic"
A = [0.0, 0.4, -0.9]
B = [0.4, 0.2, 0.3]
phi = [0.0, 1.0, 0.5]
omega = 0.5
"#;

fn err(text: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match parse_scenario(text, "s.toml", &sets) {
        Err(e) => e.to_string(),
        Ok(s) => match resolve(&s) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("expected an error"),
        },
    }
}

#[test]
fn every_builtin_resolves_and_the_resolved_form_parses_back_identically() {
    for (name, _, _) in BUILTIN_SCENARIOS {
        let s = load_scenario(name, &[]).unwrap();
        let r = resolve(&s).unwrap();
        let text = toml::to_string(&r.scenario).unwrap();
        let back = parse_scenario(&text, "resolved", &[]).unwrap();
        assert_eq!(back, r.scenario, "{name}");
        // Resolving the resolved scenario changes nothing.
        assert_eq!(resolve(&back).unwrap().scenario, r.scenario);
    }
}

#[test]
fn set_overrides_values_at_a_key_path() {
    let s = parse_scenario(
        BASE,
        "s.toml",
        &[
            "controller.lambda=[12, 13, 14]".into(),
            "rates.control_hz=500".into(),
            "seed=9".into(),
        ],
    )
    .unwrap();
    match s.controller {
        sacm_io::scenario::ControllerSpec::ComputedTorque(c) => {
            assert_eq!(c.lambda, vec![12.0, 13.0, 14.0])
        }
        _ => panic!(),
    }
    assert_eq!(s.rates.control_hz, 500.0);
    assert_eq!(s.seed, 9);
}

#[test]
fn bad_scenarios_are_clear_errors() {
    let e = err(&BASE.replace("omega = 0.5", "omega = 0.5\ncolour = 1"), &[]);
    assert!(
        e.contains("colour") && e.contains("line"),
        "unknown key with line and column: {e}"
    );
    let e = err(&BASE.replace("duration = 1.0", "duration = \"long\""), &[]);
    assert!(
        e.contains("duration") && e.contains("line"),
        "wrong type: {e}"
    );
    let e = err(BASE, &["rates.control_hz=0"]);
    assert!(e.contains("rates.control_hz") && e.contains("> 0"), "{e}");
    let e = err(BASE, &["rates.integration_hz=1500"]);
    assert!(
        e.contains("rates.integration_hz") && e.contains("whole number of integration steps"),
        "{e}"
    );
    let e = err(BASE, &["duration=-1"]);
    assert!(e.contains("duration") && e.contains("-1"), "{e}");
    let e = load_scenario("no-such-scenario", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no-such-scenario") && e.contains("ct-tracking"),
        "{e}"
    );
    let e = err(BASE, &["controller.lambda=[10, -1, 10]"]);
    assert!(e.contains("lambda[1]") && e.contains("-1"), "{e}");
    let e = err(BASE, &["trajectory.B=[0.1, 0.2]"]);
    assert!(e.contains("trajectory.B") && e.contains("3 entries"), "{e}");
    let far = BASE.replace(
        "kind = \"harmonic\"\nA = [0.0, 0.4, -0.9]\nB = [0.4, 0.2, 0.3]\nphi = [0.0, 1.0, 0.5]\nomega = 0.5",
        "kind = \"cartesian-line\"\nfrom = [1.0, 0.2, 0.3]\nto = [2.5, 0.2, 0.3]\nt0 = 0.0\nt1 = 1.0",
    );
    let e = err(&far, &[]);
    assert!(
        e.contains("out of reach") && e.contains("t = "),
        "unreachable Cartesian target: {e}"
    );
    let e = err(
        BASE,
        &["event=[{kind = \"payload\", t = 5.0, m = 3.0, e = 0.2}]"],
    );
    assert!(e.contains("event[0].t") && e.contains("[0, 1]"), "{e}");
    let e = err(BASE, &["sensors.kind=\"psychic\""]);
    assert!(e.contains("sensors.kind") && e.contains("psychic"), "{e}");
    let e = err(BASE, &["controller.kind=\"magic\""]);
    assert!(e.contains("magic"), "{e}");
    let e = err(BASE, &["model.armature=[0.1, -0.2, 0.0]"]);
    assert!(e.contains("model.armature[1]") && e.contains("-0.2"), "{e}");
    let e = err(BASE, &["model.armature=[0.1, 0.2]"]);
    assert!(
        e.contains("model.armature") && e.contains("3 entries"),
        "{e}"
    );
}

#[test]
fn a_reachable_cartesian_circle_runs() {
    let text = BASE.replace(
        "kind = \"harmonic\"\nA = [0.0, 0.4, -0.9]\nB = [0.4, 0.2, 0.3]\nphi = [0.0, 1.0, 0.5]\nomega = 0.5",
        "kind = \"cartesian-circle\"\ncenter = [0.9, 0.3, 0.2]\nradius = 0.2\nplane = \"xz\"\nomega = 2.0",
    );
    let mut worst = vec![];
    for hz in ["1000", "2000"] {
        let s = parse_scenario(&text, "c.toml", &[format!("rates.control_hz={hz}")]).unwrap();
        let mut r = resolve(&s).unwrap();
        let out = r.simulation.run(&mut |_| {});
        assert!(out.stop.is_horizon(), "{:?}", out.stop);
        let tip = out.tape.column("tip_error").unwrap();
        worst.push(tip.iter().fold(0.0f64, |a, &v| a.max(v)));
        // The desired tip really is on the circle.
        let (x, z) = (
            out.tape.column("tip_d_x").unwrap(),
            out.tape.column("tip_d_z").unwrap(),
        );
        for k in (0..x.len()).step_by(50) {
            let rad = ((x[k] - 0.9).powi(2) + (z[k] - 0.2).powi(2)).sqrt();
            assert!((rad - 0.2).abs() < 1e-9, "radius {rad}");
        }
    }
    // Computed torque on an exact model tracks the circle up to the zero-order hold, whose
    // error is first order in the period.
    println!("worst tip error at 1 and 2 kHz: {worst:?} mm");
    assert!(
        worst[0] < 0.2,
        "{} mm is more than 0.1 % of the radius",
        worst[0]
    );
    let ratio = worst[0] / worst[1];
    assert!(
        (1.6..2.4).contains(&ratio),
        "halving the period should halve the error: ratio {ratio}"
    );
}

#[test]
fn the_disturbance_amplitude_is_a_percentage_of_the_nominal_peak_torque() {
    let s = parse_scenario(BASE, "s.toml", &["disturbance.amplitude_percent=5".into()]).unwrap();
    let r = resolve(&s).unwrap();
    let reference = r.scenario.disturbance.reference_torque.clone().unwrap();
    assert!(reference.iter().all(|&x| x > 0.0));
    let amp = &r.simulation.disturbance.amplitude;
    for i in 0..3 {
        assert!((amp[i] - 0.05 * reference[i]).abs() < 1e-12 * reference[i]);
    }
}

/// Issue 4: every adaptive built-in runs to its horizon with each law, and every PD + LS
/// built-in with each estimator form; the resolved scenario spells out the law's defaults.
#[test]
fn adaptive_builtins_run_with_each_law_and_pd_ls_with_each_estimator() {
    use sacm_core::sim::StopReason;
    let mut runs = 0;
    for (name, _, _) in BUILTIN_SCENARIOS {
        let variants: Vec<Vec<String>> = if name.starts_with("adaptive-") {
            ["thesis", "craig-hsu-sastry", "slotine-li", "composite"]
                .iter()
                .map(|l| vec![format!("controller.law=\"{l}\"")])
                .collect()
        } else if name.starts_with("pd-ls-") {
            [
                ("energy", "thesis", "none"),
                ("energy", "increments", "coulomb"),
                ("torque", "increments", "coulomb"),
            ]
            .iter()
            .map(|(k, d, f)| {
                vec![
                    format!("controller.estimator.kind=\"{k}\""),
                    format!("controller.estimator.discretisation=\"{d}\""),
                    format!("controller.estimator.friction=\"{f}\""),
                ]
            })
            .collect()
        } else {
            continue;
        };
        for sets in variants {
            let s = load_scenario(name, &sets).unwrap();
            let r = resolve(&s).unwrap();
            if let sacm_io::scenario::ControllerSpec::Adaptive(a) = &r.scenario.controller {
                match a.law {
                    LawKind::Thesis => assert!(a.p_a.is_some() && a.p_b.is_some()),
                    LawKind::CraigHsuSastry => assert!(a.psi.is_some()),
                    _ => assert!(a.kd.is_some()),
                }
            }
            let mut sim = r.simulation;
            let out = sim.run(&mut |_| {});
            assert!(
                matches!(out.stop, StopReason::Horizon),
                "{name} {sets:?}: {}",
                out.stop.describe()
            );
            assert!(
                out.tape.column("hat_link3.m").is_some() || name.contains("no-prior"),
                "{name}: no estimate recorded"
            );
            runs += 1;
        }
    }
    assert_eq!(runs, 11 * 4 + 4 * 3);
}

const ADAPTIVE: &str = r#"
name = "a"
duration = 0.2
[model]
name = "thesis-arm-4.79"
[controller]
kind = "adaptive"
law = "thesis"
lambda = [10.0, 10.0, 10.0]
gamma = 0.1
[trajectory]
kind = "harmonic"
A = [0.0, 0.4, -0.9]
B = [0.4, 0.2, 0.3]
phi = [0.0, 1.0, 0.5]
omega = 0.5
[sensors]
acceleration = true
"#;

#[test]
fn bad_adaptive_and_estimator_settings_are_clear_errors() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["controller.law=\"mrac\""],
            &["controller.law", "mrac", "slotine-li"],
        ),
        (
            &["controller.estimate=[\"link9\"]"],
            &["estimate", "link9", "link3"],
        ),
        (
            &["controller.estimate=\"some\""],
            &["controller.estimate", "some", "last-body"],
        ),
        (
            &["controller.gamma=[1.0, 2.0]"],
            &["controller.gamma", "2 entries", "10 entries"],
        ),
        (&["controller.gamma=-1.0"], &["controller.gamma[0]", "-1"]),
        (
            &["controller.lambda=[10.0, 0.0, 10.0]"],
            &["controller.lambda[1]", "0"],
        ),
        (
            &["controller.p_b=[0.01, -0.01, 0.01]"],
            &["controller.p_b[1]", "-0.01"],
        ),
        (
            &[
                "controller.law=\"craig-hsu-sastry\"",
                "controller.psi=[5.0, 30.0, 5.0]",
            ],
            &["controller.psi[1]", "30", "< 2 lambda"],
        ),
        (
            &[
                "controller.acceleration=\"measured\"",
                "sensors.acceleration=false",
            ],
            &["controller.acceleration", "measured"],
        ),
        (
            &["controller.bounds=[{param = \"link3.m\", lower = 5.0, upper = 1.0}]"],
            &["bounds[0]", "link3.m", "lower <= upper"],
        ),
        (
            &["controller.bounds=[{param = \"link3.mass\", lower = 0.0, upper = 1.0}]"],
            &["bounds[0].param", "link3.mass", "link3.m"],
        ),
        (
            &["controller.bounds_mode=\"clip\""],
            &["bounds_mode", "clip", "project"],
        ),
        (&["controller.adapt_every=0"], &["adapt_every", "0"]),
        (
            &["controller.friction=\"dry\""],
            &["controller.friction", "dry"],
        ),
        (
            &["controller.model.scale=-1.0"],
            &["controller.model.scale", "-1"],
        ),
    ];
    for (sets, want) in cases {
        let e = err(ADAPTIVE, sets);
        for w in *want {
            assert!(e.contains(w), "{sets:?}: '{w}' not in: {e}");
        }
    }
    // Estimators.
    let pd = load_scenario("pd-ls-large", &[]).unwrap();
    let text = toml::to_string(&pd).unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["controller.estimator.kind=\"kalman\""],
            &["estimator.kind", "kalman"],
        ),
        (
            &["controller.estimator.filter_hz=0.0"],
            &["estimator.filter_hz", "0"],
        ),
        (&["controller.estimator.k0=-1.0"], &["k0", "-1"]),
        (&["controller.estimator.lambda0=-2.0"], &["lambda0", "-2"]),
        (&["controller.estimator.gamma0=0.0"], &["gamma0", "0"]),
        (
            &["controller.estimator.forgetting=\"window\""],
            &["forgetting", "window"],
        ),
        (
            &["controller.estimator.discretisation=\"euler\""],
            &["discretisation", "euler"],
        ),
        (
            &["controller.estimator.lambda0=5000.0"],
            &["lambda0", "<= 1 / period"],
        ),
    ];
    for (sets, want) in cases {
        let e = err(&text, sets);
        for w in *want {
            assert!(e.contains(w), "{sets:?}: '{w}' not in: {e}");
        }
    }
}

#[test]
fn every_thesis_experiment_resolves_in_both_variants_under_its_own_name() {
    use sacm_io::thesis_experiments::{find, Variant, THESIS_EXPERIMENTS};
    for e in THESIS_EXPERIMENTS {
        for (spec, v) in [
            (e.id.to_string(), Variant::Default),
            (format!("{}/faithful", e.id), Variant::Faithful),
        ] {
            let (found, variant) = find(&spec).unwrap();
            assert_eq!((found.id, variant), (e.id, v));
            let s = load_scenario(&spec, &[]).unwrap();
            assert_eq!(s.name, format!("{}-{}", e.id, v.name()));
            // The same as the built-in with the settings spelled out.
            let mut sets = e.sets(v, &[]);
            sets.push(format!("name=\"{}-{}\"", e.id, v.name()));
            assert_eq!(s, load_scenario(e.scenario, &sets).unwrap(), "{spec}");
            resolve(&s).unwrap_or_else(|err| panic!("{spec}: {err}"));
        }
    }
    assert!(find("4.6.2-small/other").is_none());
}

#[test]
fn bad_supervisor_settings_name_the_field_and_value() {
    let text = BUILTIN_SCENARIOS
        .iter()
        .find(|b| b.0 == "switching-cycle")
        .unwrap()
        .2;
    for (set, wanted) in [
        (
            "controller.switch_back.criterion=\"lyapunov\"",
            "controller.switch_back.criterion: unknown variant `lyapunov`",
        ),
        (
            "controller.detection.signal=\"power\"",
            "controller.detection.signal: unknown variant `power`",
        ),
        (
            "controller.start=\"idle\"",
            "controller.start: unknown variant `idle`",
        ),
        (
            "controller.hand_back=\"nobody\"",
            "controller.hand_back: unknown variant `nobody`",
        ),
        ("controller.blend=1.5", "controller.blend is 1.5"),
        (
            "controller.detection.window=0",
            "controller.detection.window is 0",
        ),
        (
            "controller.detection.reference_time=0",
            "controller.detection.reference_time is 0",
        ),
        (
            "controller.detection.reversal_speed=-0.1",
            "controller.detection.reversal_speed is -0.1",
        ),
        (
            "controller.switch_back.tolerance=[1.0, 2.0]",
            "controller.switch_back.tolerance is 2 entries",
        ),
        (
            "controller.identification={duration = 1.0, gain_scale = 0.0}",
            "controller.identification.gain_scale is 0",
        ),
        (
            "controller.adaptive.lambda=[10.0, -1.0, 10.0]",
            "controller.adaptive.lambda[1] is -1",
        ),
    ] {
        let e = err(text, &[set]);
        assert!(e.contains(wanted), "{set}: {e}");
    }
}
