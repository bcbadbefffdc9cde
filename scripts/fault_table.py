#!/usr/bin/env python3
"""Regenerates the outcome table of docs/FAULTS.md: every fault kind injected into the
switching cycle of the thesis arm and of the Panda in each phase (adaptive tracking, PD with
identification, the hand-over back to adaptive). One command: it runs the three sweeps
`sweeps/faults-*.toml` with `sacm sweep` (their cases in parallel) and formats the cases'
rows (`cases/ID.json`: each run's summary, whose `faults.0.*` figures are the fault's
outcome, read `metrics.fault_window` = 2 s after it ends) between the page's
`<!-- fault-table -->` markers. Standard library only.

    python3 scripts/fault_table.py [--sacm target/release/sacm] [--out out/faults]
"""

import argparse
import glob
import json
import os
import shutil
import subprocess
import sys

# Sweep file, arm label, the mass parameter whose estimate the table shows, phase names in
# the order of the sweep's values (each phase has the six kinds).
SWEEPS = [
    ("sweeps/faults-thesis.toml", "thesis arm", "link3.m", ["adaptive", "PD", "hand-over"]),
    ("sweeps/faults-panda.toml", "Panda", "payload.m", ["adaptive", "PD"]),
    ("sweeps/faults-panda-handover.toml", "Panda", "payload.m", ["hand-over"]),
]
KINDS_PER_PHASE = 6


def sweep(sacm, path, out):
    r = subprocess.run([sacm, "sweep", path, "--out", out], capture_output=True, text=True,
                       env={**os.environ, "CI": "1"})
    if r.returncode != 0:
        sys.exit(f"sacm sweep {path} failed ({r.returncode}): {r.stderr}")


def rows_of(out):
    cases = []
    for f in glob.glob(os.path.join(out, "cases", "*.json")):
        c = json.load(open(f))
        cases.append((c["case"]["index"], c["row"]))
    return [row for _, row in sorted(cases, key=lambda c: c[0])]


def fmt_row(label, phase, mass, row):
    fault = row["axis.fault"] if "axis.fault" in row else None
    kind = row.get("faults.0.kind", "?")
    t = row.get("faults.0.t")
    delays = []
    k = 0
    while f"switching.changes.{k}.t" in row:
        d = row.get(f"switching.changes.{k}.detection_delay_s")
        delays.append("never" if d is None else f"{1e3 * d:.0f}")
        k += 1
    err = row.get(f"faults.0.estimate_error_percent.{mass}")
    ran = row.get("status") == "ok" and row.get("stop.reason") == "horizon"
    return (f"| {label} | {phase} ({t} s) | {kind} | {'horizon' if ran else 'STOPPED'} | "
            f"{row.get('faults.0.refused_stretches')} | "
            f"{1e3 * row.get('faults.0.safe_mode_s', 0.0):.0f} | {', '.join(delays)} | "
            f"{row.get('switching.false_alarms')} | "
            f"{'-' if err is None else format(err, '+.2f')} | "
            f"{row.get('faults.0.tip_error_max_mm', 0.0):.2f} |"), fault


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sacm", default="target/release/sacm")
    ap.add_argument("--out", default="out/faults")
    ap.add_argument("--doc", default="docs/FAULTS.md")
    a = ap.parse_args()
    lines = ["| arm | phase (fault at) | fault | run | refused stretches | safe mode, ms | "
             "detections, ms | false alarms | mass error 2 s after, % | "
             "tip error max from the fault to 2 s after, mm |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for path, label, mass, phases in SWEEPS:
        out = os.path.join(a.out, os.path.splitext(os.path.basename(path))[0])
        # A sweep resumes from the cases it finds; the table is this binary's.
        shutil.rmtree(out, ignore_errors=True)
        sweep(a.sacm, path, out)
        rows = rows_of(out)
        if len(rows) != KINDS_PER_PHASE * len(phases):
            sys.exit(f"{path}: {len(rows)} cases, expected {KINDS_PER_PHASE * len(phases)}")
        for i, row in enumerate(rows):
            line, _ = fmt_row(label, phases[i // KINDS_PER_PHASE], mass, row)
            lines.append(line)
            print(line, file=sys.stderr)
    doc = open(a.doc).read()
    head, rest = doc.split("<!-- fault-table -->", 1)
    _, tail = rest.split("<!-- /fault-table -->", 1)
    open(a.doc, "w").write(
        head + "<!-- fault-table -->\n" + "\n".join(lines) + "\n<!-- /fault-table -->" + tail)


if __name__ == "__main__":
    main()
