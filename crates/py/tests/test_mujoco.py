"""MuJoCo, an independent physics engine, as the oracle of the package's controllers and of
sacm's plant:

- the supervisor (built from `sacm.Scenario("switching-cycle")` on the Panda) controlling a
  MuJoCo simulation of the Panda (python/examples/mujoco_panda.py) detects the grasp and the
  drop within 50 ms and identifies the payload's mass within 2 %;
- sacm's plant and MuJoCo (implicitfast), fed the same torque sequence on the same URDF (the
  light-wrist damped, frictional Panda of scripts/mujoco_plant.py), agree: to 1e-9 without
  friction (the same scheme), and within the tolerance docs/PLANT.md derives with it.
"""

import importlib.util
import sys

import mujoco  # noqa: F401  (scripts/test_python.sh installs it: a missing MuJoCo fails, not skips)
import numpy as np
import pytest

import sacm


def load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def cosim(repo):
    return load(repo / "python" / "examples" / "mujoco_panda.py", "mujoco_panda").cosimulate()


def test_the_supervisor_in_mujoco_detects_both_changes_within_50_ms(cosim):
    for change, delay in cosim["detection_delay_s"].items():
        assert delay is not None and 0 <= delay <= 0.05, (change, delay)
    # Both hand-overs back to adaptive mode happened, and no alarm without a change.
    modes = [m for _, m in cosim["switches"]]
    assert modes == ["adaptive", "pd", "adaptive", "pd", "adaptive"], cosim["switches"]
    assert cosim["final_mode"] == "adaptive"


def test_the_supervisor_in_mujoco_identifies_the_payload_mass_within_2_percent(cosim):
    m, truth = cosim["identified_mass_kg"], cosim["true_mass_kg"]
    assert m is not None and abs(m - truth) <= 0.02 * truth, (m, truth)


@pytest.fixture(scope="module")
def plant(repo):
    return load(repo / "scripts" / "mujoco_plant.py", "mujoco_plant")


def sacm_open_loop(repo, sets):
    fx = repo / "fixtures" / "mujoco"
    base = {"model.name": str(fx / "light_wrist_panda.urdf"),
            "controller.file": str(fx / "tau.csv")}
    base.update(sets)
    return sacm.run(str(fx / "open_loop.toml"), set=base)


def trajectory(run, every, n=7):
    ts = run.timeseries
    cols = [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
    return np.column_stack([ts.column(c).to_numpy() for c in cols])[::every]


def test_the_torque_sequence_is_the_committed_one(plant, repo):
    tau = plant.torque_sequence()
    rows = np.loadtxt(repo / "fixtures" / "mujoco" / "tau.csv", delimiter=",", skiprows=2)
    idx = np.round(rows[:, 0] / plant.H).astype(int)
    assert np.array_equal(tau[idx], rows[:, 1:])


def test_without_friction_the_plant_is_mujocos_implicitfast_to_rounding(plant, repo):
    _, m = plant.model(repo / "fixtures" / "mujoco" / "light_wrist_panda.urdf", frictionless=True)
    theirs = np.array(plant.simulate(m, plant.torque_sequence()))[:, 1:]
    run = sacm_open_loop(repo, {"plant.coulomb": [0.0] * 7})
    assert run.completed, run.stop
    ours = trajectory(run, plant.RECORD_EVERY)
    assert ours.shape == theirs.shape
    assert np.abs(ours - theirs).max() <= 1e-9


def test_with_friction_the_plant_follows_mujoco_within_the_derived_tolerance(plant, repo):
    """The tolerance of docs/PLANT.md ("Against MuJoCo"), per joint, on sacm's run: both
    first-order schemes' truncation h * integral |qdd|, MuJoCo's extra travel at each stick
    onset h |qd-| h D / M_ii, and its creep (1 - d) h^2 |a0| per stuck step."""
    urdf = repo / "fixtures" / "mujoco" / "light_wrist_panda.urdf"
    _, m = plant.model(urdf)
    theirs = np.array(plant.simulate(m, plant.torque_sequence()))[:, 1:8]
    run = sacm_open_loop(repo, {})
    assert run.completed, run.stop
    ts = run.timeseries
    n, h, d = 7, plant.H, plant.SOLIMP[0]
    q = np.column_stack([ts.column(f"q{i}").to_numpy() for i in range(1, n + 1)])
    qd = np.column_stack([ts.column(f"qd{i}").to_numpy() for i in range(1, n + 1)])
    tau = np.column_stack([ts.column(f"tau{i}").to_numpy() for i in range(1, n + 1)])
    arm = sacm.Model.from_urdf(str(urdf))
    damping = np.array(plant.DAMPING)
    # The model's own mass matrix and frictionless acceleration, with the armature.
    arm_m = arm.crba(q[1:]) + np.diag(plant.ARMATURE)
    a0 = np.linalg.solve(arm_m, (tau[1:] - damping * qd[1:]
                                 - arm.nonlinear_effects(q[1:], qd[1:]))[..., None])[..., 0]
    tol = h * np.abs(np.diff(qd, axis=0)).sum(axis=0)
    stuck = qd[1:] == 0.0
    onset = stuck & (qd[:-1] != 0.0)
    diag = np.diagonal(arm_m, axis1=1, axis2=2)
    tol += (onset * h * np.abs(qd[:-1]) * h * damping / diag).sum(axis=0)
    tol += (stuck * (1.0 - d) * h * h * np.abs(a0)).sum(axis=0)
    err = np.abs(q[::plant.RECORD_EVERY] - theirs).max(axis=0)
    assert np.all(err <= tol), (err, tol)
    assert stuck.mean() > 0.1  # the sequence does exercise the stick-slip
