//! Defaults derived from the arm and the control rate, and the sampled-loop check
//! (sacm_core::config::derive).

use nalgebra::Matrix2;
use proptest::prelude::*;
use sacm_core::config::*;
use sacm_core::control::{Measurement, Reference};
use sacm_core::model::builtin::builtin;

const PERIOD: f64 = 1e-3;

fn ctx(q0: &[f64]) -> BuildContext<'_> {
    BuildContext {
        period: PERIOD,
        q0,
        acceleration_measured: true,
        path: &[],
    }
}

/// The closed-loop matrix of `qdd = -p e - d ed` under a zero-order hold, integrated
/// exactly over `t`, and its spectral radius from nalgebra's eigenvalues.
fn radius_by_eigenvalues(p: f64, d: f64, t: f64) -> f64 {
    let a = Matrix2::new(1.0, t, 0.0, 1.0);
    let b = nalgebra::Vector2::new(t * t / 2.0, t);
    let k = nalgebra::RowVector2::new(p, d);
    let m = a - b * k;
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

proptest! {
    #[test]
    fn the_closed_form_radius_is_the_eigenvalue_radius(p in 1.0f64..1e7, d in 0.1f64..4e3) {
        let a = sampled_loop_radius(p, d, PERIOD);
        let b = radius_by_eigenvalues(p, d, PERIOD);
        prop_assert!((a - b).abs() < 1e-9 * (1.0 + b), "{a} vs {b}");
    }

    #[test]
    fn jury_limits_separate_stable_from_unstable_loops(p in 1.0f64..1e7, d in 0.1f64..4e3) {
        let stable = d < 2.0 / PERIOD && p < 2.0 * d / PERIOD;
        let r = radius_by_eigenvalues(p, d, PERIOD);
        // Away from the boundary (where the radius is 1 to rounding) the two agree.
        if (r - 1.0).abs() > 1e-9 {
            prop_assert_eq!(stable, r < 1.0, "p {} d {} radius {}", p, d, r);
        }
    }
}

#[test]
fn the_sampling_bandwidth_keeps_a_60_degree_margin() {
    let w = sampling_bandwidth(PERIOD);
    // Crossover of the critically damped loop and the hold's phase lag there.
    let wc = w * (2.0 + 5f64.sqrt()).sqrt();
    let margin = (2.0 * wc / w).atan() - wc * PERIOD / 2.0;
    assert!(
        (margin.to_degrees() - 60.0).abs() < 1e-9,
        "{}",
        margin.to_degrees()
    );
    // The derived loop is stable when sampled.
    assert!(sampled_loop_radius(w * w, 2.0 * w, PERIOD) < 1.0);
}

#[test]
fn every_controller_builds_with_its_gains_derived_from_the_arm() {
    for arm in ["thesis-arm-5.40", "puma560"] {
        let model = builtin(arm).unwrap();
        let n = model.dof();
        let q0 = vec![0.3; n];
        let mut specs = vec![
            ControllerSpec::Pd(PdControllerSpec::default()),
            ControllerSpec::ComputedTorque(ComputedTorqueSpec::default()),
            ControllerSpec::Supervisor(Box::default()),
        ];
        for law in [
            LawKind::Thesis,
            LawKind::CraigHsuSastry,
            LawKind::SlotineLi,
            LawKind::Composite,
        ] {
            specs.push(ControllerSpec::Adaptive(Box::new(AdaptiveSpec {
                law,
                ..Default::default()
            })));
        }
        let (kp, kv) = default_pd_gains(&model, &q0, &[], PERIOD).unwrap();
        let mut h = nalgebra::DMatrix::zeros(n, n);
        sacm_core::dynamics::crba::crba(
            &model,
            &mut sacm_core::dynamics::crba::CrbaWs::new(&model),
            &q0,
            &mut h,
        )
        .unwrap();
        for (i, (p, d)) in kp.iter().zip(&kv).enumerate() {
            // Critically damped on the locked inertia: kv^2 = 4 kp H_ii.
            assert!(
                (d * d - 4.0 * p * h[(i, i)]).abs() < 1e-9 * d * d,
                "{arm} joint {i}"
            );
        }
        // The coupled loop is no faster than a decoupled one at the sampling bandwidth: the
        // eigenvalues of H^-1 Kp and H^-1 Kv (nalgebra's general eigensolver on the
        // products, not the builder's symmetric form) within omega_T^2 and 2 omega_T, and
        // stable when sampled.
        let wt = sampling_bandwidth(PERIOD);
        let hinv = h.clone().try_inverse().unwrap();
        for (k, limit) in [(&kp, wt * wt), (&kv, 2.0 * wt)] {
            let prod =
                &hinv * nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(k));
            let top = prod
                .complex_eigenvalues()
                .iter()
                .map(|z| z.re)
                .fold(0.0, f64::max);
            assert!(top <= limit * (1.0 + 1e-9), "{arm}: {top} > {limit}");
        }
        assert!(coupled_loop_radius(&model, &q0, &kp, &kv, PERIOD).unwrap() < 1.0);
        for mut spec in specs {
            let mut c = build_controller(&model, &mut spec, &ctx(&q0))
                .unwrap_or_else(|e| panic!("{arm}: {e}"));
            let (qd, qdd) = (vec![0.0; n], vec![0.0; n]);
            let y = Measurement {
                q: &q0,
                qd: &qd,
                qdd: Some(&qdd),
                tau: None,
            };
            let rq: Vec<f64> = q0.iter().map(|x| x + 0.01).collect();
            let r = Reference {
                q: &rq,
                qd: &qd,
                qdd: &qdd,
            };
            let mut tau = vec![0.0; n];
            c.step(0.0, &y, &r, &mut tau).unwrap();
            assert!(tau.iter().all(|x| x.is_finite()), "{arm}: {tau:?}");
            // What was derived is written back.
            match &spec {
                ControllerSpec::Pd(p) => assert_eq!(p.kp, kp),
                ControllerSpec::ComputedTorque(c) => assert_eq!(c.lambda.len(), n),
                ControllerSpec::Adaptive(a) => {
                    assert_eq!(a.lambda.len(), n);
                    assert!(matches!(a.gamma, GainSpec::ByUnit(_)));
                }
                ControllerSpec::Supervisor(s) => {
                    assert_eq!(s.pd.kv, kv);
                    assert!(matches!(s.estimator.gamma0, GainSpec::ByUnit(_)));
                }
                other => panic!("not built here: {other:?}"),
            }
        }
    }
}

#[test]
fn gains_unstable_at_the_control_rate_are_refused_with_a_working_value() {
    let model = builtin("thesis-arm-5.40").unwrap();
    let q0 = [0.0, 0.5, -0.5];
    let h = apparent_inertia(&model, &q0).unwrap();
    let (kp, kv) = default_pd_gains(&model, &q0, &[], PERIOD).unwrap();
    let mut bad_kv = kv.clone();
    bad_kv[2] = 2.5 * h[2] / PERIOD;
    let mut spec = ControllerSpec::Pd(PdControllerSpec {
        kp: kp.clone(),
        kv: bad_kv,
        ..Default::default()
    });
    let e = build_controller(&model, &mut spec, &ctx(&q0))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("controller.kv[2]") && e.contains("joint 3"),
        "{e}"
    );
    // The derived gains build, and their coupled sampled loop is stable (what refused the
    // others is the coupled loop's spectral radius).
    let mut spec = ControllerSpec::Pd(PdControllerSpec {
        kp: kp.clone(),
        kv: kv.clone(),
        ..Default::default()
    });
    assert!(build_controller(&model, &mut spec, &ctx(&q0)).is_ok());
    assert!(coupled_loop_radius(&model, &q0, &kp, &kv, PERIOD).unwrap() < 1.0);
    let mut bad = kv.clone();
    bad[2] = 2.5 * h[2] / PERIOD;
    assert!(coupled_loop_radius(&model, &q0, &kp, &bad, PERIOD).unwrap() >= 1.0);
    // kp beyond 2 kv / T.
    let mut bad_kp = kp.clone();
    bad_kp[0] = 2.0 * kv[0] / PERIOD * 1.01;
    let mut spec = ControllerSpec::Pd(PdControllerSpec {
        kp: bad_kp,
        kv: kv.clone(),
        ..Default::default()
    });
    let e = build_controller(&model, &mut spec, &ctx(&q0))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("controller.kp[0]") && e.contains("joint 1"),
        "{e}"
    );
    // A servo bandwidth past 1 / T.
    let mut spec = ControllerSpec::ComputedTorque(ComputedTorqueSpec {
        lambda: vec![10.0, 1500.0, 10.0],
        ..Default::default()
    });
    let e = build_controller(&model, &mut spec, &ctx(&q0))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("[1]") && e.contains("joint 2"), "{e}");
}

/// The velocity noise the encoder default is derived from, against the sensor model itself:
/// a joint moving at a slowly varying speed of one to five counts per sample (at a constant
/// speed the quantisation error is a rotation by a fixed fraction of a count, whose
/// differences have variance `beta (1 - beta)` instead of `1/6`; a varying speed sweeps
/// `beta`), sampled by the realistic sensors with the default filter; the RMS of the measured
/// velocity's error over 40 000 samples matches `quantisation_velocity_noise` to within a
/// few per cent.
#[test]
fn the_quantisation_noise_formula_matches_the_realistic_sensors() {
    use sacm_core::sim::sensors::{SensorKind, Sensors};
    let fc = default_velocity_cutoff_hz(PERIOD);
    assert!((fc - 309.6).abs() < 0.5, "{fc}");
    for cpr in [65536.0, 524288.0] {
        let mut s = Sensors::new(
            SensorKind::Realistic {
                counts_per_rev: cpr,
                velocity_cutoff_hz: fc,
                noise_q: 0.0,
                noise_qd: 0.0,
            },
            1,
            PERIOD,
            7,
        );
        // One to five counts per sample at the coarser encoder.
        let (v0, dv, w) = (0.3137, 0.2, 0.9);
        let (mut sum, mut count) = (0.0, 0);
        for k in 0..41_000 {
            let t = k as f64 * PERIOD;
            let q = 0.1 + v0 * t + dv / w * (1.0 - (w * t).cos());
            let v = v0 + dv * (w * t).sin();
            s.measure(&[q], &[v], &[0.0]);
            if k >= 1000 {
                sum += (s.qd[0] - v).powi(2);
                count += 1;
            }
        }
        let measured = (sum / count as f64).sqrt();
        let predicted = quantisation_velocity_noise(std::f64::consts::TAU / cpr, PERIOD, fc);
        assert!(
            (measured / predicted - 1.0).abs() < 0.05,
            "cpr {cpr}: {measured} against {predicted}"
        );
    }
}

/// The encoder default is the smallest power of two whose quantisation noise, through the
/// derived PD damping, stays within 2 % of the payload torque on every joint: it meets the
/// bound, and half as many counts would not.
#[test]
fn the_encoder_default_is_the_coarsest_that_keeps_the_payload_precision() {
    for arm in ["puma560", "thesis-arm-5.40"] {
        let model = builtin(arm).unwrap();
        let q0 = vec![0.3; model.dof()];
        let fc = default_velocity_cutoff_hz(PERIOD);
        let cpr = default_counts_per_rev(&model, &q0, PERIOD, fc).unwrap();
        assert_eq!(cpr.log2().fract(), 0.0, "{arm}: {cpr}");
        let (_, kv) = default_pd_gains(&model, &q0, &[], PERIOD).unwrap();
        let m_s = payload_scale(&model, &q0).unwrap();
        let g = model.gravity().norm();
        // The lever of each joint to the tip frame, at least the tip body's size: here the
        // distance from the joint's origin to the tip at q0 bounds it from below, so the
        // worst joint's margin is checked with the smaller lever (a stricter test).
        let worst = |counts: f64| {
            let sv = quantisation_velocity_noise(std::f64::consts::TAU / counts, PERIOD, fc);
            kv.iter().map(|k| k * sv).fold(0.0, f64::max)
        };
        let rb = tip_body_size(&model);
        let allowed_min = PRECISION * m_s * g * rb;
        let allowed_max = PRECISION * m_s * g * model.reach();
        assert!(worst(cpr) <= allowed_max * (1.0 + 1e-12), "{arm}");
        assert!(
            worst(cpr / 2.0) > allowed_min,
            "{arm}: {cpr} is not the coarsest"
        );
    }
}

/// With the payload the arm is sized for in the estimate and not on the plant (just dropped),
/// Slotine-Li's loop `H qdd = -(lambda H_hat + K_D) ed - lambda K_D e` (the feedforward
/// `H_hat qdd_r` carries `lambda H_hat ed`) sampled at 1 kHz stays stable with the derived
/// `lambda`, coupled through the full mass matrices.
#[test]
fn the_adaptive_lambda_keeps_the_dropped_payload_loop_stable() {
    use nalgebra::{DMatrix, DVector};
    use sacm_core::dynamics::crba::{crba, CrbaWs};
    use sacm_core::model::Payload;
    for arm in ["puma560", "thesis-arm-5.40"] {
        let model = builtin(arm).unwrap();
        let n = model.dof();
        let q0 = vec![0.3; n];
        let mut spec = AdaptiveSpec {
            law: LawKind::Composite,
            ..Default::default()
        };
        build_adaptive_law(&model, &mut spec, &ctx(&q0), "controller").unwrap();
        let (lambda, kd) = (spec.lambda.clone(), spec.kd.clone().unwrap());
        let mass = |m: &sacm_core::model::Model| {
            let mut h = DMatrix::zeros(n, n);
            crba(m, &mut CrbaWs::new(m), &q0, &mut h).unwrap();
            h
        };
        let bare = mass(&model);
        let mut loaded = model.clone();
        let tip = &model.frames()[model.tip_frame()];
        loaded
            .attach_payload(Payload::point_mass(
                "m_s",
                tip.body,
                payload_scale(&model, &q0).unwrap(),
                tip.placement.trans,
            ))
            .unwrap();
        let h_hat = mass(&loaded);
        let inv = bare.clone().try_inverse().unwrap();
        let l = DMatrix::from_diagonal(&DVector::from_column_slice(&lambda));
        let k = DMatrix::from_diagonal(&DVector::from_column_slice(&kd));
        let p = &inv * &l * &k;
        let d = &inv * (&h_hat * &l + &k);
        let t = PERIOD;
        let eye = DMatrix::<f64>::identity(n, n);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, 0), (n, n))
            .copy_from(&(&eye - &p * (t * t / 2.0)));
        a.view_mut((0, n), (n, n))
            .copy_from(&(&eye * t - &d * (t * t / 2.0)));
        a.view_mut((n, 0), (n, n)).copy_from(&(-&p * t));
        a.view_mut((n, n), (n, n)).copy_from(&(&eye - &d * t));
        let radius = a
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        println!("{arm}: lambda {lambda:?}, radius {radius}");
        assert!(radius < 1.0, "{arm}: {radius}");
        let wt = sampling_bandwidth(PERIOD);
        let rho = payload_inertia_ratio(&model, &q0).unwrap();
        for i in 0..n {
            assert!(
                lambda[i] * (rho[i] + 2.0) <= 3.0 * wt * (1.0 + 1e-12),
                "{arm} joint {i}"
            );
        }
    }
}

/// `acceleration = "auto"` follows the sensors: measured where they deliver the acceleration,
/// filtered otherwise, written back; `"measured"` without it stays a clear error.
#[test]
fn the_acceleration_source_follows_the_sensors() {
    let model = builtin("puma560").unwrap();
    let q0 = vec![0.3; model.dof()];
    for (measured, want) in [
        (true, AccelerationChoice::Measured),
        (false, AccelerationChoice::Filtered),
    ] {
        for law in [LawKind::Thesis, LawKind::CraigHsuSastry] {
            let mut spec = AdaptiveSpec {
                law,
                ..Default::default()
            };
            assert_eq!(spec.acceleration, AccelerationChoice::Auto);
            let ctx = BuildContext {
                acceleration_measured: measured,
                path: &[],
                ..ctx(&q0)
            };
            build_adaptive_law(&model, &mut spec, &ctx, "controller").unwrap();
            assert_eq!(spec.acceleration, want, "{law:?}, measured {measured}");
        }
    }
    let mut spec = AdaptiveSpec {
        law: LawKind::Thesis,
        acceleration: AccelerationChoice::Measured,
        ..Default::default()
    };
    let ctx = BuildContext {
        acceleration_measured: false,
        path: &[],
        ..ctx(&q0)
    };
    let e = build_adaptive_law(&model, &mut spec, &ctx, "controller")
        .err()
        .expect("measured acceleration without it is refused")
        .to_string();
    assert!(e.contains("controller.acceleration"), "{e}");
}
