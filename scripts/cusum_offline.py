#!/usr/bin/env python3
"""Offline CUSUM on a supervisor run's recorded detection signal.

For each run directory written by `sacm run` (timeseries.parquet with the columns mode,
detect_signal and detect_threshold), forms x = signal / baseline in adaptive mode (baseline =
threshold / factor) and the one-sided CUSUM g_k = max(0, g_{k-1} + (x_k - nu) h), reset
outside adaptive mode. Prints the largest g inside [t_event, t_event + 1 s) for each event
time given, and the largest g elsewhere after `--skip` seconds.

    python scripts/cusum_offline.py --nu 1.5 --events 8 16 --skip 5 RUN_DIR...
"""

import argparse

import numpy as np
import pandas as pd


def cusum(path, nu, factor):
    d = pd.read_parquet(f"{path}/timeseries.parquet")
    t = d["t"].to_numpy()
    thr = d["detect_threshold"].to_numpy()
    adaptive = (d["mode"].to_numpy() == 1) & np.isfinite(thr)
    x = np.where(adaptive, d["detect_signal"].to_numpy() / (thr / factor), 0.0)
    h = float(t[1] - t[0])
    g = np.zeros_like(x)
    for k in range(1, len(x)):
        g[k] = max(0.0, g[k - 1] + (x[k] - nu) * h) if adaptive[k] else 0.0
    return t, g


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nu", type=float, default=1.5)
    ap.add_argument("--factor", type=float, default=4.0)
    ap.add_argument("--events", type=float, nargs="*", default=[])
    ap.add_argument("--skip", type=float, default=0.0)
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    for run in a.runs:
        t, g = cusum(run, a.nu, a.factor)
        near = np.zeros_like(t, dtype=bool)
        parts = []
        for te in a.events:
            w = (t >= te) & (t < te + 1.0)
            near |= w
            parts.append(f"event {te:g} s: {g[w].max() if w.any() else 0.0:.3f}")
        rest = ~near & (t >= a.skip)
        k = int(np.argmax(np.where(rest, g, -1.0)))
        parts.append(f"elsewhere: {g[k]:.3f} at {t[k]:.2f} s")
        print(run, "; ".join(parts))


if __name__ == "__main__":
    main()
