#!/usr/bin/env python3
"""Generate Pinocchio reference fixtures for sacm's dynamics tests.

Writes fixtures/pinocchio/<case>.json (relative to the repository root, found
from this file's location). Deterministic: every case uses its own numpy
Generator seeded from (SEED, case index), so output depends only on the
pinocchio / numpy versions.

    pip install pin==4.1.0 example-robot-data
    python scripts/pinocchio_fixtures.py

Every state is checked for self-consistency before it is written
(regressor @ parameters == tau, energy regressors reproduce the energies,
M qdd + nle == tau, C qd + g == nle, rnea(aba(tau)) == tau).
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

SEED = 20261214
N_STATES = 16
GRAVITY = [0.0, 0.0, -9.81]

REPO = Path(__file__).resolve().parent.parent
OUT_DIR = REPO / "fixtures" / "pinocchio"
PANDA_URDF = "models/urdf/panda/panda.urdf"
UR5_URDF = "models/urdf/ur5/ur5.urdf"
UR10_URDF = "models/urdf/ur10/ur10.urdf"
XARM7_URDF = "models/urdf/xarm7/xarm7.urdf"
Z1_URDF = "models/urdf/z1/z1.urdf"
KINOVA_URDF = "models/urdf/kinova_j2s6s200/kinova_j2s6s200.urdf"
FINGER_LOCK = 0.02  # m, both Panda finger joints in the locked variant
Z1_GRIPPER_LOCK = -0.5  # rad, the Z1's jointGripper (limits [-1.5707, 0]) in the locked variant
# Rotor inertias (kg m^2) for the UR5 armature case: Pinocchio adds them to M's diagonal, to
# rnea (armature * qdd), aba and the kinetic energy, but not to the regressors.
UR5_ARMATURE = [0.6, 0.5, 0.3, 0.08, 0.05, 0.02]

# (m2, m3, a2, a3, e2, e3)
THESIS_SETS = {
    "4.79": (10.0, 5.0, 1.0, 0.6, 0.6, 0.25),
    "5.40": (10.0, 15.0, 1.0, 0.6, 0.6, 0.25),
    "4.81": (20.0, 15.0, 1.5, 1.0, 0.7, 0.4),
}


# ---------------------------------------------------------------- models

def point_mass(m, c):
    return pin.Inertia(m, np.array(c, dtype=float), np.zeros((3, 3)))


def thesis_arm(m2, m3, a2, a3, e2, e3):
    """3-dof RZ-RZ-RZ arm; joint2 placed with Rx(+pi/2), joint3 at (a2,0,0)."""
    model = pin.Model()
    model.name = "thesis_arm"
    placements = [
        pin.SE3.Identity(),
        pin.SE3(pin.utils.rotate("x", math.pi / 2), np.zeros(3)),
        pin.SE3(np.eye(3), np.array([a2, 0.0, 0.0])),
    ]
    bodies = [pin.Inertia.Zero(), point_mass(m2, [e2, 0, 0]), point_mass(m3, [e3, 0, 0])]
    parent = 0
    for k, (M, I) in enumerate(zip(placements, bodies), start=1):
        jid = model.addJoint(parent, pin.JointModelRZ(), M, f"joint{k}")
        model.appendBodyToJoint(jid, I, pin.SE3.Identity())
        jframe = model.addJointFrame(jid, -1)
        model.addBodyFrame(f"link{k}", jid, pin.SE3.Identity(), jframe)
        parent = jid
    model.addFrame(pin.Frame("tip", parent, model.getFrameId("link3"),
                             pin.SE3(np.eye(3), np.array([a3, 0.0, 0.0])),
                             pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
    return model


def urdf_model(rel):
    model = pin.buildModelFromUrdf(str(REPO / rel))  # mimic=False: all joints independent
    model.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
    return model


def locked_model(rel, locked):
    """`rel` with the joints of `locked` fixed at their positions (buildReducedModel)."""
    full = urdf_model(rel)
    qref = pin.neutral(full)
    ids = []
    for name, val in locked.items():
        jid = full.getJointId(name)
        qref[full.joints[jid].idx_q] = val
        ids.append(jid)
    red = pin.buildReducedModel(full, ids, qref)
    red.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
    return red, locked


def panda_locked():
    return locked_model(PANDA_URDF,
                        {"panda_finger_joint1": FINGER_LOCK, "panda_finger_joint2": FINGER_LOCK})


# ---------------------------------------------------------------- helpers

def joint_type(jm):
    s = jm.shortname()
    if "RUB" in s or "RevoluteUnbounded" in s:
        return "continuous"
    if "Prismatic" in s or s.startswith("JointModelP"):
        return "prismatic"
    if "Revolute" in s or s.startswith("JointModelR"):
        return "revolute"
    raise ValueError(f"unsupported joint type {s}")


def angles_to_pin(model, q_ang):
    """Angles / positions (one per dof) -> pinocchio configuration vector."""
    q = np.zeros(model.nq)
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        x = q_ang[jm.idx_v]
        if jm.nq == 2 and jm.nv == 1:
            q[jm.idx_q], q[jm.idx_q + 1] = math.cos(x), math.sin(x)
        elif jm.nq == 1 and jm.nv == 1:
            q[jm.idx_q] = x
        else:
            raise ValueError(f"unsupported joint {jm.shortname()}")
    return q


def sample_urdf_q(model, rng):
    q = np.zeros(model.nv)
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        lo = model.lowerPositionLimit[jm.idx_q]
        hi = model.upperPositionLimit[jm.idx_q]
        if joint_type(jm) == "continuous" or not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
            lo, hi = -math.pi, math.pi
        q[jm.idx_v] = rng.uniform(lo, hi)
    return q


def sample_thesis_q(model, rng):
    q1 = rng.uniform(-math.pi, math.pi)
    q2 = rng.uniform(-1.2, 1.2)
    q3 = rng.uniform(0.2, 2.5) * (1.0 if rng.uniform() < 0.5 else -1.0)
    return np.array([q1, q2, q3])


def fl(a):
    """numpy -> nested lists of Python floats (full repr precision in JSON)."""
    return np.asarray(a, dtype=float).tolist()


def check(name, got, want, rtol=1e-9):
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    scale = max(1.0, float(np.max(np.abs(want))) if want.size else 1.0)
    err = float(np.max(np.abs(got - want))) if want.size else 0.0
    assert err <= rtol * scale, f"{name}: max abs err {err:.3e} (scale {scale:.3e})"


# ---------------------------------------------------------------- fixture

def make_state(model, data, params, q_ang, qd, qdd, tau_in):
    nv = model.nv
    q = angles_to_pin(model, q_ang)

    tau = pin.rnea(model, data, q, qd, qdd).copy()
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    nle = pin.nonLinearEffects(model, data, q, qd).copy()
    C = pin.computeCoriolisMatrix(model, data, q, qd).copy()
    Y = pin.computeJointTorqueRegressor(model, data, q, qd, qdd).copy()
    ke = float(pin.computeKineticEnergy(model, data, q, qd))
    pe = float(pin.computePotentialEnergy(model, data, q))
    ke_reg = np.asarray(pin.computeKineticEnergyRegressor(model, data, q, qd)).reshape(-1).copy()
    pe_reg = np.asarray(pin.computePotentialEnergyRegressor(model, data, q)).reshape(-1).copy()
    qdd_fwd = pin.aba(model, data, q, qd, tau_in).copy()

    pin.forwardKinematics(model, data, q)
    pos = [data.oMi[i].translation.copy() for i in range(1, model.njoints)]
    rot = [data.oMi[i].rotation.copy() for i in range(1, model.njoints)]
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, model.njoints - 1,
                             pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()

    # self-consistency (the armature is outside the regressors)
    arm = np.asarray(model.armature, dtype=float)
    assert Y.shape == (nv, params.size), Y.shape
    check("regressor @ params + armature qdd vs rnea", Y @ params + arm * qdd, tau)
    check("ke regressor + rotor energy", ke_reg @ params + 0.5 * arm @ (qd * qd), ke)
    check("pe regressor", pe_reg @ params, pe)
    check("M qdd + nle vs rnea", M @ qdd + nle, tau)
    check("C qd + g vs nle", C @ qd + g, nle)
    check("rnea(aba) vs tau_in", pin.rnea(model, data, q, qd, qdd_fwd), tau_in)
    check("ke = qd'Mqd/2", 0.5 * qd @ M @ qd, ke)
    check("rnea(q,0,0) vs g", pin.rnea(model, data, q, np.zeros(nv), np.zeros(nv)), g)
    assert np.all(np.linalg.eigvalsh(M) > 0), "mass matrix not positive definite"

    return {
        "q": fl(q_ang), "qd": fl(qd), "qdd": fl(qdd), "tau_in": fl(tau_in),
        "tau": fl(tau), "mass_matrix": fl(M), "gravity": fl(g),
        "nonlinear_effects": fl(nle), "coriolis_matrix": fl(C),
        "regressor": fl(Y),
        "kinetic_energy": ke, "potential_energy": pe,
        "kinetic_energy_regressor": fl(ke_reg), "potential_energy_regressor": fl(pe_reg),
        "qdd_forward": fl(qdd_fwd),
        "joint_positions": [fl(p) for p in pos],
        "joint_rotations": [fl(r) for r in rot],
        "jacobian_last": fl(J),
    }


def make_case(case, index, model, source, locked, sample_q):
    rng = np.random.default_rng([SEED, index])
    data = model.createData()
    nv = model.nv
    params = np.concatenate([model.inertias[i].toDynamicParameters()
                             for i in range(1, model.njoints)])
    states = []
    for _ in range(N_STATES):
        q_ang = sample_q(model, rng)
        qd = rng.uniform(-2.0, 2.0, nv)
        qdd = rng.uniform(-5.0, 5.0, nv)
        tau_in = rng.uniform(-20.0, 20.0, nv)
        states.append(make_state(model, data, params, q_ang, qd, qdd, tau_in))
    return {
        "generator": "scripts/pinocchio_fixtures.py",
        "pinocchio_version": pin.__version__,
        "case": case,
        "source": source,
        "locked": locked,
        "armature": fl(model.armature),
        "gravity": fl(model.gravity.linear),
        "joints": [model.names[i] for i in range(1, model.njoints)],
        "joint_types": [joint_type(model.joints[i]) for i in range(1, model.njoints)],
        "parameters": [fl(model.inertias[i].toDynamicParameters()) for i in range(1, model.njoints)],
        "states": states,
    }


def cases():
    """(case, model, source, locked, sampler) in a fixed order."""
    out = []
    for tag, case in (("4.79", "thesis_arm_4_79"), ("5.40", "thesis_arm_5_40"),
                      ("4.81", "thesis_arm_4_81")):
        out.append((case, thesis_arm(*THESIS_SETS[tag]), f"builtin:thesis-arm set {tag}", {},
                    sample_thesis_q))
    out.append(("panda", urdf_model(PANDA_URDF), PANDA_URDF, {}, sample_urdf_q))
    red, locked = panda_locked()
    out.append(("panda_locked", red, PANDA_URDF, locked, sample_urdf_q))
    out.append(("ur5", urdf_model(UR5_URDF), UR5_URDF, {}, sample_urdf_q))
    ur5a = urdf_model(UR5_URDF)
    ur5a.armature = np.array(UR5_ARMATURE)
    out.append(("ur5_armature", ur5a, UR5_URDF, {}, sample_urdf_q))
    # Appended after the cases above, so their indices (and seeds, and bytes) stay the same.
    out.append(("ur10", urdf_model(UR10_URDF), UR10_URDF, {}, sample_urdf_q))
    out.append(("xarm7", urdf_model(XARM7_URDF), XARM7_URDF, {}, sample_urdf_q))
    out.append(("z1", urdf_model(Z1_URDF), Z1_URDF, {}, sample_urdf_q))
    red, locked = locked_model(Z1_URDF, {"jointGripper": Z1_GRIPPER_LOCK})
    out.append(("z1_locked", red, Z1_URDF, locked, sample_urdf_q))
    out.append(("kinova_j2s6s200", urdf_model(KINOVA_URDF), KINOVA_URDF, {}, sample_urdf_q))
    return out


def main():
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    for index, (case, model, source, locked, sampler) in enumerate(cases()):
        fixture = make_case(case, index, model, source, locked, sampler)
        path = OUT_DIR / f"{case}.json"
        with open(path, "w") as f:
            json.dump(fixture, f, indent=1)
            f.write("\n")
        print(f"{path.relative_to(REPO)}: nq={model.nq} nv={model.nv} "
              f"states={len(fixture['states'])} bytes={path.stat().st_size}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
