#!/usr/bin/env python3
"""Memory and output of `sacm run` against the horizon (BENCHMARKS.md, "Memory and output
against the horizon"): the default scenario at each horizon, every output on, the peak
resident memory from the kernel's accounting of each run (`wait4`'s `ru_maxrss`, what
`/usr/bin/time` prints) and the size of each file written. Prints a markdown table. Standard library only.

    python3 scripts/long_runs.py [--sacm target/release/sacm] [--out /tmp/sacm-long]
        [--durations 24 60 600 3600] [--set KEY=VALUE]...
"""

import argparse
import os
import shutil
import subprocess
import sys
import time


def human(n):
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n} B"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sacm", default="target/release/sacm")
    ap.add_argument("--out", default="/tmp/sacm-long")
    ap.add_argument("--durations", type=float, nargs="+", default=[24.0, 60.0, 600.0, 3600.0])
    ap.add_argument("--set", action="append", default=[], help="an extra --set for every run")
    a = ap.parse_args()
    files = ["timeseries.parquet", "log.parquet", "timeseries.csv"]
    print("| horizon | peak RSS | wall | " + " | ".join(files) + " |")
    print("|---|---|---|" + "---|" * len(files))
    for d in a.durations:
        out = os.path.join(a.out, f"d{d:g}")
        shutil.rmtree(out, ignore_errors=True)
        args = [a.sacm, "run", "--set", f"duration={d}", "--out", out]
        for s in a.set:
            args += ["--set", s]
        start = time.monotonic()
        # wait4 gives this child's own peak resident memory.
        with open(out + ".log", "w") as log:
            p = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
            _, status, usage = os.wait4(p.pid, 0)
        wall = time.monotonic() - start
        code = os.waitstatus_to_exitcode(status)
        if code not in (0, 3):
            sys.exit(f"{' '.join(args)} failed ({code}): see {out}.log")
        rss_kb = usage.ru_maxrss
        sizes = [
            human(os.path.getsize(os.path.join(out, f)))
            if os.path.exists(os.path.join(out, f))
            else "not written"
            for f in files
        ]
        print(f"| {d:g} s | {rss_kb / 1e3:.1f} MB | {wall:.1f} s | " + " | ".join(sizes) + " |")
        sys.stdout.flush()
        shutil.rmtree(out, ignore_errors=True)
        os.remove(out + ".log")


if __name__ == "__main__":
    main()
