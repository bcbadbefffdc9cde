#!/usr/bin/env python3
"""The Python package's cost over the Rust core, each pair measured in this one run:

- one-state `Model.rnea` from Python against the Rust `rnea` call (`Model._rust_rnea_ns`:
  the same model, workspace and state, timed in Rust);
- `Supervisor.step` from Python against the Rust step of the same supervisor
  (`_rust_step_ns`, on an identical second instance) on the thesis arm, in adaptive mode;
- a batch of 1e5 states through `Model.rnea` against a Python loop over `pinocchio.rnea`
  (Panda, fingers locked; python/examples/batched_dynamics.py).

The fastest of repeated passes for both sides of each pair (this machine is shared: the
fastest pass is the one least disturbed, timeit's advice). Prints a markdown table
(BENCHMARKS.md, "Python package").

    python python/bench/overhead.py
"""

import pathlib
import sys
import timeit

import numpy as np

import sacm

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python" / "examples"))


def per_call_ns(stmt, env, calls, passes=21):
    """ns per execution of `stmt` (inline, as timeit runs it: no wrapper call counted)."""
    return min(timeit.repeat(stmt, globals=env, number=calls, repeat=passes)) * 1e9 / calls


def rnea_overhead(name):
    m = sacm.Model.builtin(name)
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-1, 1, m.dof) for _ in range(3))
    py = per_call_ns("m.rnea(q, qd, qdd)", {"m": m, "q": q, "qd": qd, "qdd": qdd}, 10000)
    rust = min(m._rust_rnea_ns(q, qd, qdd, 10000, 1) for _ in range(21))
    return py, rust


def supervisor_overhead():
    arm = sacm.Model.builtin("thesis-arm")
    q0 = np.array([0.0, 0.6, -0.6])
    make = lambda: sacm.Supervisor(arm, q0=q0, start="adaptive")
    z = np.zeros(3)
    steps = 10000
    py_times, rust_times = [], []
    grid = 1e-3 * np.arange(steps)
    for _ in range(11):
        a, b = make(), make()
        env = {"a": a, "grid": grid, "q0": q0, "z": z}
        py_times.append(per_call_ns("for t in grid: a.step(t, q0, z, q0, z, z)", env, 1, 1)
                        / steps)
        rust_times.append(b._rust_step_ns(0.0, q0, z, q0, z, z, steps))
        assert a.mode == b.mode == "adaptive"
    return min(py_times), min(rust_times)


def main():
    rows = []
    for name in ("thesis-arm", "puma560"):
        py, rust = rnea_overhead(name)
        rows.append((f"`Model.rnea`, one state, {name}", py, rust, "<= 1000 ns more"))
    py, rust = supervisor_overhead()
    rows.append(("`Supervisor.step`, thesis arm, adaptive mode", py, rust, "<= 2000 ns more"))
    print("| call | Python (ns) | Rust (ns) | Python - Rust (ns) | target |")
    print("|---|---:|---:|---:|---|")
    for what, py, rust, target in rows:
        print(f"| {what} | {py:.0f} | {rust:.0f} | {py - rust:.0f} | {target} |")
    import batched_dynamics

    r = batched_dynamics.compare(100_000)
    print(f"\nBatch of {r['states']} states, Panda: sacm {1e3 * r['sacm_batch_s']:.1f} ms, Python "
          f"loop over pinocchio.rnea ({r['pinocchio']}) {1e3 * r['pinocchio_loop_s']:.1f} ms: "
          f"**{r['speedup']:.1f}x** (target >= 10x); largest difference "
          f"{r['max_scaled_difference']:.1e}")


if __name__ == "__main__":
    main()
