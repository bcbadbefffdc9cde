#!/usr/bin/env python3
"""Robotics Toolbox reference fixtures for sacm's built-in DH models (the PUMA 560).

Writes fixtures/rtb/<case>.json (relative to the repository root, found from this file's
location). The oracle is the Robotics Toolbox for Python's own model,
`roboticstoolbox.models.DH.Puma560()` (Corke & Armstrong-Helouvry 1994, the parameters
sacm's `puma560` cites), not a copy of sacm's numbers.

    pip install roboticstoolbox-python==1.5.0
    python scripts/rtb_fixtures.py

Cases:
- `puma560`: the Toolbox model as shipped, friction off (`nofriction(True, True)`), so `rne`
  and `inertia` include the motor armature `Jm G^2`;
- `puma560_rigid`: the same with `Jm = 0` (sacm's `puma560-rigid`).

Each state holds q, qd, qdd (seeded uniform draws: q within the joint limits, qd in
[-2, 2] rad/s, qdd in [-5, 5] rad/s^2), `tau = rne(q, qd, qdd)`, `mass_matrix =
inertia(q)`, `gravity = gravload(q)` and the friction torque the Toolbox applies,
`friction = friction(qd)` of the model *with* its friction (a torque added to the motor
torque: negative for positive velocity). The per-joint `G`, `B`, `Tc` (`[Tc+, Tc-]`, motor
side) and `Jm` are stored too, so a test can form the documented difference between the
Toolbox's asymmetric Coulomb friction and sacm's symmetric one (the mean of |Tc+| and
|Tc-|). Before writing, every state is checked for self-consistency at 1e-12 relative:
`inertia(q) qdd + rne(q, qd, 0) == rne(q, qd, qdd)` and `rne(q, 0, 0) == gravload(q)`.
"""

import json
import sys
from pathlib import Path

import numpy as np
import roboticstoolbox as rtb

SEED = 20261217
N_STATES = 20
REPO = Path(__file__).resolve().parent.parent
OUT_DIR = REPO / "fixtures" / "rtb"


def floats(a):
    """numpy -> nested lists of Python floats (full repr precision in JSON)."""
    return np.asarray(a, dtype=float).tolist()


def check(what, ours, theirs, tol=1e-12):
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    scale = max(1.0, float(np.max(np.abs(theirs))))
    err = float(np.max(np.abs(ours - theirs)))
    if err > tol * scale:
        sys.exit(f"self-check failed: {what}: {err} > {tol} * {scale}")


def case(name, rigid, index):
    with_friction = rtb.models.DH.Puma560()
    if rigid:
        for link in with_friction.links:
            link.Jm = 0.0
    robot = with_friction.nofriction(coulomb=True, viscous=True)
    n = robot.n
    rng = np.random.default_rng([SEED, index])
    lo, hi = robot.qlim[0], robot.qlim[1]
    states = []
    for _ in range(N_STATES):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2.0, 2.0, n)
        qdd = rng.uniform(-5.0, 5.0, n)
        tau = robot.rne(q, qd, qdd)
        m = robot.inertia(q)
        g = robot.gravload(q)
        check("M qdd + h == tau", m @ qdd + robot.rne(q, qd, np.zeros(n)), tau)
        check("rne(q, 0, 0) == gravload", robot.rne(q, np.zeros(n), np.zeros(n)), g)
        states.append(
            {
                "q": floats(q),
                "qd": floats(qd),
                "qdd": floats(qdd),
                "tau": floats(tau),
                "mass_matrix": floats(m),
                "gravity": floats(g),
                "friction": floats(with_friction.friction(qd)),
            }
        )
    links = with_friction.links
    return {
        "case": name,
        "source": "roboticstoolbox.models.DH.Puma560()" + (" with Jm = 0" if rigid else ""),
        "roboticstoolbox_version": rtb.__version__,
        "numpy_version": np.__version__,
        "seed": [SEED, index],
        "gravity": floats(robot.gravity),
        "joints": {
            "G": [float(l.G) for l in links],
            "B": [float(l.B) for l in links],
            "Tc": [floats(l.Tc) for l in links],
            "Jm": [float(l.Jm) for l in links],
            "m": [float(l.m) for l in links],
        },
        "states": states,
    }


def main():
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    for index, (name, rigid) in enumerate([("puma560", False), ("puma560_rigid", True)]):
        fixture = case(name, rigid, index)
        path = OUT_DIR / f"{name}.json"
        with open(path, "w") as f:
            json.dump(fixture, f, indent=1)
            f.write("\n")
        print(f"wrote {path.relative_to(REPO)} ({len(fixture['states'])} states)")


if __name__ == "__main__":
    main()
