#!/usr/bin/env python3
"""MuJoCo oracle for sacm's implicit plant step (docs/PLANT.md).

Writes, under fixtures/mujoco/ (paths from the repository root, found from this file):

  light_wrist_panda.urdf  the Panda's arm (models/urdf/panda/panda.urdf, joints 1-7, no hand),
                          joints made `continuous` (no limits: neither simulator enforces the
                          same limit model), links 6 and 7 scaled to light wrist links
                          (link 7's axial inertia about 1e-4 kg m^2), URDF damping and friction
                          on every joint: stiff for explicit RK4 at 1 kHz on the wrist
  light_wrist_panda.xml   the MJCF MuJoCo compiled from it with the settings below (for reading)
  tau.csv                 the seeded torque sequence (t, tau1..tau7; a row where it changes)
  trajectory.csv          MuJoCo's q, qd every RECORD_EVERY steps
  trajectory_frictionless.csv  the same torques with frictionloss = 0 (damping kept)
  meta.json               settings: timestep, integrator, armature, q0, soft-constraint
                          parameters, versions
  open_loop.toml          the sacm scenario that replays tau.csv (run from the repository root)

MuJoCo settings, chosen deliberately:
  - integrator implicitfast, timestep 1 ms (= sacm's control and integration step): its
    velocity update is (M + h D) dv = h (tau - c - D v + f_constraint), sacm's without friction.
  - frictionloss as a near-hard constraint: solimpfriction = (0.9999, 0.9999, ...) (MuJoCo's
    largest impedance d; the stuck joint's acceleration keeps (1 - d) = 1e-4 of its
    unconstrained value) and solreffriction timeconst = 2 h (the smallest MuJoCo accepts), so
    the reference acceleration is -v / h (stop within the step). MuJoCo's defaults
    (0.9, 0.95; 0.02 s) let a stuck light link creep by ~0.1 rad here.
  - Newton solver, tolerance 1e-12, 200 iterations; no geoms (no contacts); discardvisual,
    fusestatic off, inertiafromgeom off (the URDF inertials as they are).
  - armature through the spec (URDF has none), the same values as the scenario's model.armature.
  - torques as qfrc_applied (joint space), held over each step.

    pip install mujoco==4.1.0
    python scripts/mujoco_plant.py
"""

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "fixtures" / "mujoco"
SRC = REPO / "models" / "urdf" / "panda" / "panda.urdf"
NAME = "light_wrist_panda"

H = 1e-3  # s, MuJoCo timestep = sacm's control period
STEPS = 2000  # 2 s
RECORD_EVERY = 5
SEED = 20261218
# Inertia scale of the wrist links: link 7's axial inertia 0.004815 / 48 ~ 1.0e-4 kg m^2.
SCALE = {"panda_link6": 0.1, "panda_link7": 1.0 / 48.0}
DAMPING = [1.0, 1.0, 0.8, 0.8, 0.5, 0.5, 0.5]  # N m s / rad (URDF dynamics damping)
FRICTION = [0.8, 0.8, 0.6, 0.6, 0.3, 0.2, 0.1]  # N m (URDF dynamics friction)
ARMATURE = [0.1, 0.1, 0.05, 0.05, 0.01, 0.0, 0.0]  # kg m^2 (scenario model.armature)
Q0 = [0.0, math.pi, 0.0, 0.0, 0.0, 0.0, 0.0]  # hanging down: no gravity instability
SOLIMP = [0.9999, 0.9999, 0.001, 0.5, 2.0]
SOLREF = [2 * H, 1.0]
# Torque levels: uniform in +-LEVEL (N m), held 80-300 steps, 20-step raised-cosine ramps,
# zero over the last quarter (the arm comes to rest and sticks).
LEVEL = [6.4, 6.4, 4.8, 4.8, 0.6, 0.4, 0.2]
RAMP = 20
DIGITS = 6  # torques rounded to 1e-6 N m before use, so the CSV holds exactly what was applied


def light_wrist_urdf():
    root = ET.parse(SRC).getroot()
    links = [f"panda_link{i}" for i in range(8)]
    joints = [f"panda_joint{i}" for i in range(1, 8)]
    robot = ET.Element("robot", name=NAME)
    robot.append(ET.Comment(
        " Written by scripts/mujoco_plant.py from models/urdf/panda/panda.urdf (Apache-2.0, "
        "models/urdf/panda/LICENSE): joints 1-7 as continuous, no hand, links 6 and 7 "
        "inertias scaled by 0.1 and 1/48, damping and friction set. "))
    for link in root.findall("link"):
        name = link.get("name")
        if name not in links:
            continue
        new = ET.SubElement(robot, "link", name=name)
        src = link.find("inertial")
        inertial = ET.SubElement(new, "inertial")
        ET.SubElement(inertial, "origin", src.find("origin").attrib)
        k = SCALE.get(name, 1.0)
        ET.SubElement(inertial, "mass", value=repr(float(src.find("mass").get("value")) * k))
        ET.SubElement(inertial, "inertia",
                      {a: repr(float(v) * k) for a, v in src.find("inertia").attrib.items()})
    for joint in root.findall("joint"):
        name = joint.get("name")
        if name not in joints:
            continue
        i = joints.index(name)
        new = ET.SubElement(robot, "joint", name=name, type="continuous")
        ET.SubElement(new, "origin", joint.find("origin").attrib)
        ET.SubElement(new, "parent", link=joint.find("parent").get("link"))
        ET.SubElement(new, "child", link=joint.find("child").get("link"))
        ET.SubElement(new, "axis", xyz=joint.find("axis").get("xyz"))
        ET.SubElement(new, "dynamics", damping=repr(DAMPING[i]), friction=repr(FRICTION[i]))
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def torque_sequence():
    rng = np.random.default_rng(SEED)
    tau = np.zeros((STEPS, 7))
    for j in range(7):
        k, level = 0, 0.0
        while k < STEPS:
            duration = int(rng.integers(80, 300))
            new = 0.0 if k >= 0.75 * STEPS else float(rng.uniform(-LEVEL[j], LEVEL[j]))
            for s in range(k, min(STEPS, k + duration)):
                r = min(1.0, (s - k) / RAMP)
                tau[s, j] = level + (new - level) * (0.5 - 0.5 * math.cos(math.pi * r))
            level, k = new, k + duration
    return np.round(tau, DIGITS)


def model(urdf_path, frictionless=False):
    spec = mujoco.MjSpec.from_file(str(urdf_path))
    spec.compiler.discardvisual = True
    spec.compiler.fusestatic = False
    spec.compiler.balanceinertia = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = H
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.tolerance = 1e-12
    spec.option.iterations = 200
    spec.option.gravity = [0.0, 0.0, -9.81]
    names = [f"panda_joint{i}" for i in range(1, 8)]
    for j in spec.joints:
        i = names.index(j.name)
        j.armature = ARMATURE[i]
        j.solref_friction = SOLREF
        j.solimp_friction = SOLIMP
        if frictionless:
            j.frictionloss = 0.0
    m = spec.compile()
    assert m.nv == 7 and m.ngeom == 0, (m.nv, m.ngeom)
    assert list(m.dof_damping) == DAMPING, m.dof_damping
    assert list(m.dof_frictionloss) == ([0.0] * 7 if frictionless else FRICTION)
    assert list(m.dof_armature) == ARMATURE
    assert not any(m.jnt_limited)
    return spec, m


def simulate(m, tau):
    d = mujoco.MjData(m)
    d.qpos[:] = Q0
    mujoco.mj_forward(m, d)
    rows = [[0.0, *d.qpos, *d.qvel]]
    for k in range(STEPS):
        d.qfrc_applied[:] = tau[k]
        mujoco.mj_step(m, d)
        assert np.all(np.isfinite(d.qvel))
        if (k + 1) % RECORD_EVERY == 0:
            rows.append([round((k + 1) * H, 9), *d.qpos, *d.qvel])
    return rows


def write_csv(path, header, rows, comment):
    with open(path, "w") as f:
        f.write(f"# {comment}\n")
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(repr(float(x)) for x in r) + "\n")


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    urdf = OUT / f"{NAME}.urdf"
    urdf.write_text(light_wrist_urdf())
    spec, m = model(urdf)
    (OUT / f"{NAME}.xml").write_text(spec.to_xml())
    tau = torque_sequence()
    # Only the rows where the torque changes (the controller holds each row).
    changes = [k for k in range(STEPS) if k == 0 or np.any(tau[k] != tau[k - 1])]
    write_csv(OUT / "tau.csv", ["t"] + [f"tau{i}" for i in range(1, 8)],
              [[round(k * H, 9), *tau[k]] for k in changes],
              f"scripts/mujoco_plant.py, seed {SEED}: joint torques (N m), each row held until the next")
    header = ["t"] + [f"q{i}" for i in range(1, 8)] + [f"qd{i}" for i in range(1, 8)]
    rows = simulate(m, tau)
    write_csv(OUT / "trajectory.csv", header, rows,
              f"MuJoCo {mujoco.__version__} implicitfast, h = {H} s, tau.csv applied as qfrc_applied")
    _, free = model(urdf, frictionless=True)
    write_csv(OUT / "trajectory_frictionless.csv", header, simulate(free, tau),
              f"MuJoCo {mujoco.__version__} implicitfast, h = {H} s, tau.csv, frictionloss = 0")
    meta = {
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "timestep": H,
        "steps": STEPS,
        "record_every": RECORD_EVERY,
        "integrator": "implicitfast",
        "solver": "newton",
        "tolerance": 1e-12,
        "solref_friction": SOLREF,
        "solimp_friction": SOLIMP,
        "damping": DAMPING,
        "frictionloss": FRICTION,
        "armature": ARMATURE,
        "q0": Q0,
        "seed": SEED,
        "wrist_smallest_principal_inertia": [float(m.body_inertia[m.nbody - 2].min()),
                                float(m.body_inertia[m.nbody - 1].min())],
    }
    (OUT / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")
    (OUT / "open_loop.toml").write_text(f'''# The MuJoCo oracle's run (scripts/mujoco_plant.py): the light-wrist Panda, hanging down,
# driven open loop by tau.csv. Run from the repository root: sacm run fixtures/mujoco/open_loop.toml
name = "mujoco-open-loop"
description = "light-wrist Panda (damping, Coulomb friction, armature) driven open loop by MuJoCo's torque sequence"
duration = {STEPS * H}

[model]
name = "fixtures/mujoco/{NAME}.urdf"
armature = {json.dumps(ARMATURE)}

[controller]
kind = "open-loop"
file = "fixtures/mujoco/tau.csv"

[trajectory]
kind = "setpoint"
q = {json.dumps(Q0)}

[rates]
control_hz = {1.0 / H}

[output]
plots = false
parquet = false
''')
    print(f"wrote {OUT}: {len(changes)} torque rows, {len(rows)} trajectory rows")


if __name__ == "__main__":
    main()
