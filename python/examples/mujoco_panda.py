#!/usr/bin/env python3
"""sacm's switching supervisor controlling a MuJoCo simulation of the Franka Panda.

The arm is the committed Panda URDF (models/urdf/panda/panda.urdf; the fingers fixed at
0.02 m, visual and collision meshes dropped: no contacts), loaded by both MuJoCo and sacm
from the same file. The loop is this script's: MuJoCo integrates the arm (1 ms, the
``implicitfast`` integrator: the URDF gives joint damping), sacm's supervisor computes the
torque every millisecond from MuJoCo's joint positions and velocities and the torque
MuJoCo applied over the last period (the command clipped at the URDF's effort limits). The reference, the
controller's configuration and the payload events are the built-in ``switching-cycle`` on
this arm (``sacm.Scenario``: every gain derived from the arm): at 8 s a payload the size the
arm is built for is grasped, at 16 s it is dropped; here that is done to MuJoCo's model, by
changing the mass, centre of mass and inertia of the body that holds the hand.

Prints the detection delay of each change, the returns to adaptive mode, and the payload
mass the supervisor identified (the estimate it handed to the adaptive law at the return
after the grasp) against the truth.

    pip install ./crates/py mujoco
    python python/examples/mujoco_panda.py
"""

import math
import pathlib
import re
import sys
import tempfile

import mujoco
import numpy as np

import sacm

REPO = pathlib.Path(__file__).resolve().parents[2]
PANDA = REPO / "models" / "urdf" / "panda" / "panda.urdf"
FINGER = 0.02  # m, each finger's opening


def panda_urdf(path):
    """The Panda URDF without meshes, the fingers welded at FINGER along their axes."""
    text = PANDA.read_text()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)

    def weld(m):
        block = m.group(0)
        xyz = [float(v) for v in re.search(r'<origin[^>]*xyz="([^"]+)"', block).group(1).split()]
        axis = [float(v) for v in re.search(r'<axis xyz="([^"]+)"', block).group(1).split()]
        moved = " ".join(repr(x + FINGER * a) for x, a in zip(xyz, axis))
        block = re.sub(r'type="prismatic"', 'type="fixed"', block)
        block = re.sub(r'(<origin[^>]*xyz=")[^"]+(")', r"\g<1>" + moved + r"\g<2>", block)
        block = re.sub(r"<limit[^>]*/>|<dynamics[^>]*/>|<axis[^>]*/>", "", block)
        return block

    text = re.sub(r'<joint name="panda_finger_joint\d" type="prismatic">.*?</joint>', weld, text,
                  flags=re.S)
    path.write_text(text)
    return path


def mujoco_model(urdf):
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.compiler.discardvisual = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = 1e-3
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -9.81]
    m = spec.compile()
    assert m.nv == 7 and m.ngeom == 0, (m.nv, m.ngeom)
    return m


def with_point_mass(mass0, com0, iquat0, inertia0, mp, p):
    """A body's (mass, com, principal-axes quaternion, principal inertias) with a point mass
    mp (kg) at p (m, body frame) added."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, iquat0)
    r = r.reshape(3, 3)
    i_com = r @ np.diag(inertia0) @ r.T
    m1 = mass0 + mp
    c1 = (mass0 * com0 + mp * p) / m1

    def shift(m, d):
        return m * (d @ d * np.eye(3) - np.outer(d, d))

    i1 = i_com + shift(mass0, com0 - c1) + shift(mp, p - c1)
    w, v = np.linalg.eigh(i1)
    if np.linalg.det(v) < 0:
        v[:, 0] = -v[:, 0]
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, v.reshape(-1))
    return m1, c1, q, w


def cosimulate(verbose=False):
    with tempfile.TemporaryDirectory() as tmp:
        urdf = panda_urdf(pathlib.Path(tmp) / "panda.urdf")
        m = mujoco_model(urdf)
        scen = sacm.Scenario("switching-cycle", set={"model.name": str(urdf)})
    arm = scen.model
    assert arm.dof == 7
    ctrl = scen.controller()
    cfg = scen.config
    attach = next(e for e in cfg["event"] if e["kind"] == "attach")
    detach = next(e for e in cfg["event"] if e["kind"] == "detach")
    effort = np.array(cfg["actuators"]["torque_limit"] or [math.inf] * 7)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, attach["body"])
    saved = (m.body_mass[body].copy(), m.body_ipos[body].copy(), m.body_iquat[body].copy(),
             m.body_inertia[body].copy())
    loaded = with_point_mass(*saved, attach["mass"], np.array(attach["position"]))
    d = mujoco.MjData(m)
    d.qpos[:] = scen.q0
    d.qvel[:] = scen.qd0
    mujoco.mj_forward(m, d)
    h = scen.period
    steps = int(round(scen.duration / h))
    switches, identified = [], None
    applied = None  # the torque MuJoCo applied over the last period (after the limits)
    for k in range(steps):
        t = k * h
        for e, values in ((attach, loaded), (detach, saved)):
            if abs(t - e["t"]) < 0.5 * h:
                (m.body_mass[body], m.body_ipos[body], m.body_iquat[body],
                 m.body_inertia[body]) = values
                mujoco.mj_setConst(m, mujoco.MjData(m))
        q_d, qd_d, qdd_d = scen.reference(t)
        before = ctrl.mode
        tau = ctrl.step(t, d.qpos, d.qvel, q_d, qd_d, qdd_d, tau_measured=applied)
        tau = np.clip(tau, -effort, effort)  # the URDF's effort limits, as sacm's actuators
        applied = tau
        if ctrl.mode != before:
            switches.append((t, ctrl.mode))
            if ctrl.mode == "adaptive" and attach["t"] < t < detach["t"] and identified is None:
                identified = ctrl.estimate()["payload"]["mass"]
        d.qfrc_applied[:] = tau
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qvel)):
            raise RuntimeError(f"MuJoCo's state is not finite at t = {t} s")
    detections = {}
    for name, e in (("grasp", attach), ("drop", detach)):
        to_pd = [t for t, mode in switches if mode == "pd" and t >= e["t"]]
        detections[name] = to_pd[0] - e["t"] if to_pd else None
    tip = d.xpos[body]
    result = {
        "detection_delay_s": detections,
        "switches": switches,
        "identified_mass_kg": identified,
        "true_mass_kg": attach["mass"],
        "events": ctrl.events(),
        "final_mode": ctrl.mode,
        "final_q_error_rad": float(np.abs(d.qpos - scen.reference(scen.duration)[0]).max()),
        "tip": tip.tolist(),
    }
    if verbose:
        print(f"Panda in MuJoCo {mujoco.__version__} (implicitfast, 1 ms), sacm {sacm.__version__}")
        for name, e in (("grasp", attach), ("drop", detach)):
            dd = detections[name]
            print(f"{name} at {e['t']} s: " + (f"detected after {1e3 * dd:.0f} ms" if dd is not None
                                               else "not detected"))
        for t, mode in switches:
            print(f"  t = {t:.3f} s -> {mode}")
        if identified is None:
            print("no return to adaptive mode after the grasp")
        else:
            err = 100 * (identified - attach["mass"]) / attach["mass"]
            print(f"identified payload {identified:.4f} kg, truth {attach['mass']:.4f} kg "
                  f"({err:+.2f} %)")
    return result


if __name__ == "__main__":
    r = cosimulate(verbose=True)
    ok = all(v is not None and v <= 0.05 for v in r["detection_delay_s"].values())
    sys.exit(0 if ok else 1)
