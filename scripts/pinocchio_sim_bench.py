#!/usr/bin/env python3
"""A peer for `sacm bench sim`: the default scenario's loop written with Pinocchio from Python.

Thesis arm (set 4.79, built as in pinocchio_fixtures.py), computed torque with lambda = 10
(one pin.rnea per control step), the harmonic trajectory of Eq. 4.80 (A = [0, 0.4, -0.9],
B = [0.4, 0.2, 0.3], phi = [0, pi/3, pi/6], omega = 0.5), 1 kHz control with zero-order
hold, RK4 at 1 kHz (four pin.aba per step), every control step recorded into a preallocated
array. Prints `real-time factor N` (median over --reps runs of --duration simulated seconds).

    python scripts/pinocchio_sim_bench.py [--duration 10] [--reps 5]
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pinocchio_fixtures as fx  # noqa: E402


def run(model, data, duration):
    dt = 1e-3
    steps = int(round(duration / dt))
    lam = 10.0
    kp, kv = lam * lam, 2.0 * lam
    A = np.array([0.0, 0.4, -0.9])
    B = np.array([0.4, 0.2, 0.3])
    phi = np.array([0.0, np.pi / 3, np.pi / 6])
    w = 0.5
    k = np.array([[10.0, 8.0], [6.0, 4.0], [2.0, 1.0]])

    def ref(t):
        w1, w2 = k[:, 0] * w, k[:, 1] * w
        s1, c1 = np.sin(w1 * t + phi), np.cos(w1 * t + phi)
        s2, c2 = np.sin(w2 * t + phi), np.cos(w2 * t + phi)
        return A + B * (s1 + s2), B * (w1 * c1 + w2 * c2), -B * (w1 * w1 * s1 + w2 * w2 * s2)

    q, qd, _ = ref(0.0)
    tape = np.empty((steps + 1, 10))
    for i in range(steps + 1):
        t = i * dt
        qr, qdr, qddr = ref(t)
        u = qddr + kv * (qdr - qd) + kp * (qr - q)
        tau = pin.rnea(model, data, q, qd, u)
        tape[i, 0] = t
        tape[i, 1:4] = q
        tape[i, 4:7] = qd
        tape[i, 7:10] = tau
        if i == steps:
            break
        k1q, k1v = qd, pin.aba(model, data, q, qd, tau)
        k2q, k2v = qd + 0.5 * dt * k1v, pin.aba(model, data, q + 0.5 * dt * k1q, qd + 0.5 * dt * k1v, tau)
        k3q, k3v = qd + 0.5 * dt * k2v, pin.aba(model, data, q + 0.5 * dt * k2q, qd + 0.5 * dt * k2v, tau)
        k4q, k4v = qd + dt * k3v, pin.aba(model, data, q + dt * k3q, qd + dt * k3v, tau)
        q = q + dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return tape


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    model = fx.thesis_arm(*fx.THESIS_SETS["4.79"])
    data = model.createData()
    factors = []
    for _ in range(a.reps):
        t0 = time.perf_counter()
        run(model, data, a.duration)
        factors.append(a.duration / (time.perf_counter() - t0))
    print(f"real-time factor {statistics.median(factors):.1f}")


if __name__ == "__main__":
    main()
