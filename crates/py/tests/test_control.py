"""The controllers and estimators stepped from Python: the same controller as the simulator's
(a run replayed through the Python loop gives its torques bit for bit), the configuration's
defaults are the core's, errors name the field, and the estimators identify a payload."""

import numpy as np
import pytest

import sacm

# Acceleration not measured: the recorded run holds no measured qdd to replay.
REPLAYS = [
    ("switching-cycle", {"sensors.acceleration": False}),
    ("switching-cycle-puma", {"sensors.acceleration": False}),
    ("pd-regulation", {"sensors.acceleration": False}),
    ("ct-tracking", {"sensors.acceleration": False}),
    ("adaptive-tracking-small", {"sensors.acceleration": False,
                                 "controller.acceleration": "filtered"}),
]


def cols(table, prefix, n):
    return np.column_stack([table.column(f"{prefix}{i}").to_numpy() for i in range(1, n + 1)])


@pytest.mark.parametrize("name, sets", REPLAYS)
def test_a_run_replayed_through_python_gives_its_torques_bit_for_bit(name, sets):
    run = sacm.run(name, set=sets)
    assert run.completed, run.stop
    ts = run.timeseries
    scen = sacm.Scenario(name, set=sets)
    ctrl = scen.controller()
    n = scen.model.dof
    t = ts.column("t").to_numpy()
    q, qd = cols(ts, "q", n), cols(ts, "qd", n)
    tau, tau_cmd = cols(ts, "tau", n), cols(ts, "tau_cmd", n)
    qr, qdr = cols(ts, "q_d", n), cols(ts, "qd_d", n)
    switches = 0
    for k in range(len(t)):
        q_d, qd_d, qdd_d = scen.reference(t[k])
        assert np.array_equal(q_d, qr[k]) and np.array_equal(qd_d, qdr[k])
        out = ctrl.step(t[k], q[k], qd[k], q_d, qd_d, qdd_d,
                        tau_measured=tau[k - 1] if k > 0 else None)
        assert np.array_equal(out, tau_cmd[k]), (name, k, t[k], out, tau_cmd[k])
    events = ctrl.events()
    run_events = [e for e in run.events if e["kind"].startswith("controller:")]
    assert events == run_events
    if ctrl.mode is not None:
        switches = sum(e["kind"] == "controller:switch" for e in events)
        assert switches >= 2, "the replay covers the supervisor's switches"
        assert ctrl.mode == ("pd" if ts.column("mode").to_numpy()[-1] == 0 else "adaptive")
    # reset: the same run again from the start.
    ctrl.reset()
    assert ctrl.events() == []
    q_d, qd_d, qdd_d = scen.reference(t[0])
    assert np.array_equal(ctrl.step(t[0], q[0], qd[0], q_d, qd_d, qdd_d), tau_cmd[0])


def test_the_configuration_is_the_cores_defaults_derived_from_the_arm():
    m = sacm.Model.builtin("puma560")
    s = sacm.Supervisor(m)
    c = s.config
    assert c["kind"] == "supervisor"
    assert len(c["pd"]["kp"]) == 6 and all(k > 0 for k in c["pd"]["kp"])
    assert len(c["adaptive"]["lambda"]) == 6
    # A keyword overrides exactly its key.
    s2 = sacm.Supervisor(m, detection={"window": 0.1})
    assert s2.config["detection"]["window"] == 0.1
    assert s2.config["pd"] == c["pd"]
    # Every class, with nothing but the arm: at rest on the reference each holds the arm
    # against gravity (PD's gravity compensation; the model-based laws' g(q)).
    q = np.array([0.1, -0.4, 0.3, 0.2, -0.1, 0.5])
    z = np.zeros(6)
    for cls in (sacm.PD, sacm.ComputedTorque, sacm.Adaptive):
        tau = cls(m, q0=q).step(0.0, q, z, q, z, z)
        assert np.allclose(tau, m.gravity(q), rtol=1e-9, atol=1e-9), (cls.__name__, tau)
    assert sacm.Adaptive(m, law="slotine-li").config["law"] == "slotine-li"
    assert sacm.PD(m).mode is None and s.mode in ("pd", "adaptive")


@pytest.mark.parametrize("make, message", [
    (lambda m: sacm.Supervisor(m, detection={"window": -1}), "controller.detection.window is -1"),
    (lambda m: sacm.Supervisor(m, bogus=1), "unknown field `bogus`"),
    (lambda m: sacm.Supervisor(m, detection={"window": float("nan")}), "controller.detection.window is NaN"),
    (lambda m: sacm.PD(m, kp=[1, 2]), "controller.kp is [1.0, 2.0] (2 entries), expected 3 entries"),
    (lambda m: sacm.Adaptive(m, law="nope"), "nope"),
    (lambda m: sacm.PD(m, kind="pd"), "kind is given to sacm.PD"),
    (lambda m: sacm.PD(m, period=0.0), "period is 0"),
    (lambda m: sacm.TorqueEstimator(m, forgetting="sometimes"), "sometimes"),
])
def test_bad_configuration_is_a_value_error_naming_the_field(make, message):
    m = sacm.Model.builtin("thesis-arm")
    with pytest.raises(ValueError) as e:
        make(m)
    assert message in str(e.value)


def test_bad_step_input_is_a_value_error_and_the_period_is_checked():
    m = sacm.Model.builtin("thesis-arm")
    c = sacm.PD(m)
    z = np.zeros(3)
    with pytest.raises(ValueError, match=r"qd has shape \(2,\), expected \(3,\)"):
        c.step(0.0, z, np.zeros(2), z, z, z)
    with pytest.raises(ValueError, match=r"q_d\[0\] is NaN"):
        c.step(0.0, z, z, [np.nan, 0, 0], z, z)
    c.step(0.0, z, z, z, z, z)
    with pytest.raises(ValueError, match="period"):
        c.step(0.0105, z, z, z, z, z)  # not on the 1 ms grid


def test_the_torque_estimator_identifies_a_payload_from_samples():
    """A 2 kg payload on the PUMA 560's last link; the samples' torque is the loaded arm's
    inverse dynamics along an exciting harmonic motion."""
    arm = sacm.Model.builtin("puma560-rigid")
    truth = sacm.Model.builtin("puma560-rigid")
    truth.attach_payload("load", 2.0, com=[0.0, 0.0, 0.05])
    h = 1e-3
    est = sacm.TorqueEstimator(arm, period=h, estimate="payload")
    w = np.arange(1, 7)
    for k in range(6000):
        t = k * h
        q = 0.5 * np.sin(0.7 * w * t)
        qd = 0.35 * w * np.cos(0.7 * w * t)
        qdd = -0.245 * w * w * np.sin(0.7 * w * t)
        est.update(t, q, qd, truth.rnea(q, qd, qdd), qdd=qdd)
    p = est.estimate()["payload"]
    assert abs(p["mass"] - 2.0) < 0.02, p["mass"]
    assert est.config["kind"] == "torque" and est.config["estimate"] == "payload"
    with pytest.raises(ValueError, match="expected the next sample"):
        est.update(100.0, q, qd, np.zeros(6))


@pytest.mark.parametrize("name", ["pd-ls-large", "pd-ls-disturbance-medium"])
def test_the_energy_estimator_replays_a_runs_estimate_bit_for_bit(name):
    """The PD + energy least-squares runs (Section 5.7): the run's samples through
    sacm.EnergyEstimator, configured with the run's resolved estimator keys, give the run's
    estimate at every instant."""
    run = sacm.run(name)
    scen = sacm.Scenario(name)
    cfg = dict(scen.config["controller"]["estimator"])
    assert cfg.pop("kind") == "energy"
    # The estimator runs on the PD's a priori model (its controller.model payload).
    cfg["model"] = scen.config["controller"]["model"]
    if scen.config["sensors"]["kind"] != "ideal":
        pytest.skip("the tape holds the true state, the estimator saw the sensors'")
    est = sacm.EnergyEstimator(scen.model, period=scen.period, **cfg)
    ts = run.timeseries
    n = scen.model.dof
    t = ts.column("t").to_numpy()
    q, qd, tau = cols(ts, "q", n), cols(ts, "qd", n), cols(ts, "tau", n)
    names = [c[len("hat_"):] for c in ts.column_names if c.startswith("hat_")]
    hat = np.column_stack([ts.column("hat_" + c).to_numpy() for c in names])
    for k in range(1, len(t)):
        est.update(t[k], q[k], qd[k], tau[k - 1])
        e = est.estimate()
        assert np.array_equal([e[c] for c in names], hat[k]), (name, k)


def test_a_nan_measurement_is_a_sensor_fault_not_an_error():
    """Issue "Faults and hostile input": a non-finite measurement reaches the controller's
    measurement guard, which holds the last command, enters the safe mode beyond its window
    (mode "safe", a finite torque) and leaves it once the sensors are valid again."""
    m = sacm.Model.builtin("thesis-arm")
    s = sacm.Supervisor(m, q0=[0.0, 0.5, -0.5])
    window = s.config["guard"]["window"]
    assert 0.0 < window < 0.05
    q, z = np.array([0.0, 0.5, -0.5]), np.zeros(3)
    h = 1e-3
    k = 0
    for _ in range(200):
        tau = s.step(k * h, q, z, q, z, z)
        k += 1
    last = tau.copy()
    nan = np.full(3, np.nan)
    held = s.step(k * h, nan, nan, q, z, z)
    k += 1
    assert np.array_equal(held, last), "one refused sample holds the last command"
    assert s.mode == "pd"
    for _ in range(int(round(window / h)) + 2):
        tau = s.step(k * h, nan, nan, q, z, z)
        k += 1
    assert s.mode == "safe" and np.isfinite(tau).all()
    for _ in range(int(round(window / h)) + 2):
        tau = s.step(k * h, q, z, q, z, z)
        k += 1
    assert s.mode == "pd" and np.isfinite(tau).all()
    kinds = [e["kind"] for e in s.events()]
    assert "controller:sensor-invalid" in kinds and "controller:sensor-valid" in kinds
    safe = [e for e in s.events() if e["kind"] == "controller:safe-mode"]
    assert [e["entered"] for e in safe] == [True, False]
    assert safe[0]["reason"] == "non-finite"


def test_the_guard_is_configurable_and_can_be_turned_off():
    m = sacm.Model.builtin("thesis-arm")
    c = sacm.PD(m, guard={"window": 0.01})
    assert c.config["guard"]["window"] == 0.01
    with pytest.raises(ValueError, match="guard.window"):
        sacm.PD(m, guard={"window": -1.0})
    off = sacm.PD(m, guard={"enabled": False})
    z = np.zeros(3)
    tau = off.step(0.0, np.full(3, np.nan), z, z, z, z)
    assert not np.isfinite(tau).all(), "unguarded, the NaN reaches the torque"


def test_an_estimator_leaves_out_a_non_finite_sample():
    arm = sacm.Model.builtin("puma560-rigid")
    est = sacm.TorqueEstimator(arm, period=1e-3, estimate="payload")
    before = dict(est.estimate())
    nan = np.full(6, np.nan)
    est.update(0.0, nan, nan, nan)
    assert est.estimate().keys() == before.keys()
    assert all(np.isfinite(v) for k, v in est.estimate().items() if k != "payload")


def test_the_estimators_gate_undoes_a_torque_loss_and_can_be_turned_off():
    """A drive that delivers no torque on joint 2 for 0.1 s while it reports the command:
    the gate refuses those rows and gives the identified payload back after them; without
    the gate (`gate={"enabled": False}`) they pull the estimate away."""
    arm = sacm.Model.builtin("puma560-rigid")
    truth = sacm.Model.builtin("puma560-rigid")
    truth.attach_payload("load", 2.0, com=[0.0, 0.0, 0.05])
    h = 1e-3
    w = np.arange(1, 7)

    def identify(**config):
        est = sacm.TorqueEstimator(arm, period=h, estimate="payload", **config)
        for k in range(6000):
            t = k * h
            q = 0.5 * np.sin(0.7 * w * t)
            qd = 0.35 * w * np.cos(0.7 * w * t)
            qdd = -0.245 * w * w * np.sin(0.7 * w * t)
            tau = truth.rnea(q, qd, qdd)
            if 4.0 <= t < 4.1:
                tau[1] += 50.0  # the torque reported is not the torque the joint felt
            est.update(t, q, qd, tau, qdd=qdd)
        return est

    gated = identify()
    g = gated.config["gate"]
    assert g["enabled"] and g["persistence"] > 0 and g["level_time"] > g["persistence"]
    assert 0 < g["relative_floor"] < 0.01
    off = identify(gate={"enabled": False})
    m_gated = gated.estimate()["payload"]["mass"]
    m_off = off.estimate()["payload"]["mass"]
    assert abs(m_gated - 2.0) < 0.02, m_gated
    assert abs(m_off - 2.0) > 2 * abs(m_gated - 2.0), (m_off, m_gated)
    with pytest.raises(ValueError, match="gate.false_refusal"):
        sacm.TorqueEstimator(arm, period=h, gate={"false_refusal": 2.0})
