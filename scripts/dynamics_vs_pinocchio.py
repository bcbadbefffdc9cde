#!/usr/bin/env python3
"""sacm's dynamics against Pinocchio's C++ library, alternating in one run.

For each URDF: `K` rounds, each running Pinocchio's C++ bench
(`../shared/bench/pinocchio-cpp/run.sh`, the same method as `sacm bench dynamics`: 1000 random
states, median of 21 passes) and then `sacm bench dynamics` (and, with `--batch N`, its batched
calls). Printed per algorithm: each side's best time over the rounds and their ratio Pinocchio /
sacm (noise only ever adds time, so the best of several is the steadiest figure), and the
median and range of the per-round ratios (these machines are noisy: only ratios taken side by
side mean anything).

    python3 scripts/dynamics_vs_pinocchio.py [--rounds 5] [--batch 1024] URDF...
"""
import argparse
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PIN = os.path.join(ROOT, "..", "shared", "bench", "pinocchio-cpp", "run.sh")
SACM = os.path.join(ROOT, "target", "release", "sacm")
ALGOS = ["rnea", "crba", "aba", "regressor"]


def parse(text):
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[2] == "ns":
            try:
                out[parts[0]] = float(parts[1])
            except ValueError:
                pass
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdfs", nargs="+")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--batch", type=int, default=0)
    a = ap.parse_args()
    if not os.path.exists(SACM):
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "sacm"], cwd=ROOT, check=True)
    print("| arm | algorithm | Pinocchio C++ ns | sacm ns | ratio of bests | per-round ratios "
          "(median, range) |" + (" batch ns/state | batch ratio of bests |" if a.batch else ""))
    print("|---|---|---:|---:|---:|---:|" + ("---:|---:|" if a.batch else ""))
    for urdf in a.urdfs:
        rounds = []
        for _ in range(a.rounds):
            pin = parse(subprocess.run(["bash", PIN, urdf], capture_output=True, text=True,
                                       check=True).stdout)
            cmd = [SACM, "bench", "dynamics", "--model", urdf]
            if a.batch:
                cmd += ["--batch", str(a.batch)]
            ours = parse(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
            rounds.append((pin, ours))
        name = os.path.basename(urdf)
        for k, algo in enumerate(ALGOS):
            pins = [p[algo] for p, _ in rounds]
            ours = [o[algo] for _, o in rounds]
            ratios = [p / o for p, o in zip(pins, ours)]
            row = (f"| {name if k == 0 else ''} | {algo} | {min(pins):.1f} | {min(ours):.1f} | "
                   f"**{min(pins) / min(ours):.2f}x** | {statistics.median(ratios):.2f}x "
                   f"({min(ratios):.2f}-{max(ratios):.2f}) |")
            b = f"{algo}-batch"
            if a.batch and all(b in o for _, o in rounds):
                bs = [o[b] for _, o in rounds]
                row += f" {min(bs):.1f} | **{min(pins) / min(bs):.2f}x** |"
            elif a.batch:
                row += " - | - |"
            print(row)
        sys.stdout.flush()


if __name__ == "__main__":
    main()
