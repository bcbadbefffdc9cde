#!/usr/bin/env python3
"""Batched dynamics: sacm's `Model.rnea` on a batch of states (one call, the GIL released)
against a Python loop over Pinocchio's `rnea`, on the Franka Panda (fingers locked at
0.02 m), with the largest difference between the two.

    pip install ./crates/py pin
    python python/examples/batched_dynamics.py [N]
"""

import pathlib
import sys
import time

import numpy as np

import sacm

REPO = pathlib.Path(__file__).resolve().parents[2]
PANDA = REPO / "models" / "urdf" / "panda" / "panda.urdf"
FINGERS = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}


def pinocchio_panda():
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(PANDA))
    q_ref = pin.neutral(full)
    locked = []
    for name, value in FINGERS.items():
        j = full.getJointId(name)
        q_ref[full.joints[j].idx_q] = value
        locked.append(j)
    return pin, pin.buildReducedModel(full, locked, q_ref)


def compare(count=100_000, seed=1, repeats=5):
    pin, pm = pinocchio_panda()
    data = pm.createData()
    arm = sacm.Model.from_urdf(str(PANDA), lock=FINGERS)
    assert list(pm.names)[1:] == arm.joint_names
    rng = np.random.default_rng(seed)
    q, qd, qdd = (rng.uniform(-1, 1, (count, arm.dof)) for _ in range(3))
    best_sacm = best_pin = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        ours = arm.rnea(q, qd, qdd)
        best_sacm = min(best_sacm, time.perf_counter() - t0)
        t0 = time.perf_counter()
        theirs = np.array([pin.rnea(pm, data, q[k], qd[k], qdd[k]) for k in range(count)])
        best_pin = min(best_pin, time.perf_counter() - t0)
    scale = max(1.0, float(np.abs(theirs).max()))
    return {
        "states": count,
        "sacm_batch_s": best_sacm,
        "pinocchio_loop_s": best_pin,
        "speedup": best_pin / best_sacm,
        "max_scaled_difference": float(np.abs(ours - theirs).max()) / scale,
        "pinocchio": pin.__version__,
    }


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    r = compare(n)
    print(f"Panda, {r['states']} states: sacm batch {1e3 * r['sacm_batch_s']:.1f} ms, "
          f"Python loop over pinocchio.rnea ({r['pinocchio']}) {1e3 * r['pinocchio_loop_s']:.1f} ms "
          f"({r['speedup']:.1f}x); largest difference {r['max_scaled_difference']:.1e} (scaled)")
