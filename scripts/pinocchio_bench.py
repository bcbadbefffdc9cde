#!/usr/bin/env python3
"""Time Pinocchio (Python bindings) on sacm's reference models.

Mirrors the structure of Pinocchio's own C++ timings benchmark: draw N random
states up front, then time one full pass of an algorithm over all N states;
repeat the pass --reps times and report median(pass time) / N in ns per call.

NOTE: these are Python-binding figures, so each call includes the
boost::python dispatch / argument conversion overhead (measured ~140 ns for
forwardKinematics and ~270 ns for rnea on an empty 0-dof model, pin 4.1.0),
which is a large share on small models. They are an upper bound on Pinocchio's C++
cost, not equal to it.

    python scripts/pinocchio_bench.py [--states 1000] [--reps 21] [--json OUT]
"""

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pinocchio_fixtures as fx  # noqa: E402  (model builders shared with the fixtures)

SEED = 20261214


def models():
    return [
        ("panda", fx.urdf_model(fx.PANDA_URDF), fx.sample_urdf_q),
        ("ur5", fx.urdf_model(fx.UR5_URDF), fx.sample_urdf_q),
        ("thesis_arm_5_40", fx.thesis_arm(*fx.THESIS_SETS["5.40"]), fx.sample_thesis_q),
    ]


def make_states(model, sampler, n, rng):
    qs, vs, as_, taus = [], [], [], []
    for _ in range(n):
        qs.append(np.ascontiguousarray(fx.angles_to_pin(model, sampler(model, rng))))
        vs.append(np.ascontiguousarray(rng.uniform(-2.0, 2.0, model.nv)))
        as_.append(np.ascontiguousarray(rng.uniform(-5.0, 5.0, model.nv)))
        taus.append(np.ascontiguousarray(rng.uniform(-20.0, 20.0, model.nv)))
    return qs, vs, as_, taus


def passes(model, data, st):
    qs, vs, as_, taus = st
    n = len(qs)
    rnea, crba, aba = pin.rnea, pin.crba, pin.aba
    reg, fk, jac = pin.computeJointTorqueRegressor, pin.forwardKinematics, pin.computeJointJacobians
    r = range(n)

    def p_rnea():
        for i in r:
            rnea(model, data, qs[i], vs[i], as_[i])

    def p_crba():
        for i in r:
            crba(model, data, qs[i])

    def p_aba():
        for i in r:
            aba(model, data, qs[i], vs[i], taus[i])

    def p_regressor():
        for i in r:
            reg(model, data, qs[i], vs[i], as_[i])

    def p_fk():
        for i in r:
            fk(model, data, qs[i])

    def p_jacobian():
        for i in r:
            jac(model, data, qs[i])

    return [("rnea", p_rnea), ("crba", p_crba), ("aba", p_aba),
            ("regressor", p_regressor), ("fk", p_fk), ("jacobian", p_jacobian)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=1000)
    ap.add_argument("--reps", type=int, default=21)
    ap.add_argument("--json", metavar="OUT")
    args = ap.parse_args()

    results = []
    for k, (name, model, sampler) in enumerate(models()):
        data = model.createData()
        st = make_states(model, sampler, args.states, np.random.default_rng([SEED, 100 + k]))
        for alg, fn in passes(model, data, st):
            fn()  # warm-up
            times = []
            for _ in range(args.reps):
                t0 = time.perf_counter_ns()
                fn()
                times.append(time.perf_counter_ns() - t0)
            ns = statistics.median(times) / args.states
            results.append({"model": name, "algorithm": alg, "ns_per_call": ns,
                            "nv": model.nv, "min_ns_per_call": min(times) / args.states})
            print(f"{name} {alg} {ns:.1f} ns", flush=True)

    if args.json:
        out = {
            "generator": "scripts/pinocchio_bench.py",
            "pinocchio_version": pin.__version__,
            "python": platform.python_version(),
            "machine": platform.machine(),
            "states": args.states,
            "reps": args.reps,
            "statistic": "median over reps of (pass time / states), ns per call, via Python bindings",
            "results": results,
        }
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
