#!/usr/bin/env python3
"""Regenerates the outcome table of docs/FAULTS.md: every fault kind injected into the
switching cycle of the thesis arm and of the Panda in each phase (adaptive tracking, PD with
identification, the hand-over back to adaptive), one `sacm run` per case, the table written
between the page's `<!-- fault-table -->` markers. Standard library only.

    python3 scripts/fault_table.py [--sacm target/release/sacm] [--out out/faults]
"""

import argparse
import csv
import json
import os
import subprocess
import sys

PANDA = [
    'model.name="models/urdf/panda/panda.urdf"',
    'model.lock=[{joint="panda_finger_joint1",value=0.02},{joint="panda_finger_joint2",value=0.02}]',
]
# Arm: label, settings, estimated mass column, phases (name, fault start, extra settings).
ARMS = [
    ("thesis arm", [], "hat_link3.m",
     [("adaptive", 5.0, []), ("PD", 9.0, []), ("hand-over", 11.3, [])]),
    ("Panda", PANDA, "hat_payload.m",
     [("adaptive", 5.0, []), ("PD", 10.0, []),
      # Its hand-over at 14.3 s would be read 2 s later, after the drop at 16 s: no drop.
      ("hand-over", 14.25, ['event=[{kind="attach",t=8.0}]'])]),
]
# Kind, magnitude, joint (as in crates/io/tests/faults.rs).
KINDS = [("nan", None, None), ("dropout", None, None), ("spike", 0.3, 2),
         ("stuck", None, 2), ("noise-burst", 20.0, None), ("torque-loss", None, 2)]
DURATION = 0.1


def fault(kind, t, magnitude, joint):
    f = f'kind="{kind}",t={t},duration={DURATION}'
    if magnitude is not None:
        f += f",magnitude={magnitude}"
    if joint is not None:
        f += f",joint={joint}"
    return "fault=[{" + f + "}]"


def run(sacm, out, sets):
    args = [sacm, "run", "switching-cycle", "--out", out]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True, env={**os.environ, "CI": "1"})
    return r.returncode


def rows_over(path, t0, t1):
    """The time series' rows with t in [t0, t1]."""
    with open(path) as f:
        return [r for r in csv.DictReader(f) if t0 - 1e-9 <= float(r["t"]) <= t1 + 1e-9]


def case(sacm, out, arm, phase, kind, magnitude, joint):
    label, sets, mass, _ = arm
    name, t, extra = phase
    d = os.path.join(out, f"{label.replace(' ', '-')}-{name}-{kind}")
    code = run(sacm, d, sets + extra + [fault(kind, t, magnitude, joint), "output.csv=true",
                             "output.plots=false"])
    summary = json.load(open(os.path.join(d, "summary.json")))
    events = json.load(open(os.path.join(d, "events.json")))
    end = t if kind == "spike" else t + DURATION
    rows = rows_over(os.path.join(d, "timeseries.csv"), t, end + 2.0)
    row = rows[-1]
    m, truth = float(row[mass]), float(row["true_" + mass[4:]])
    tip = max(float(r["tip_error"]) for r in rows)
    scale = truth if truth > 0 else summary_grasp(events)
    safe_t, entered = 0.0, None
    for e in events:
        if e["kind"] == "controller:safe-mode":
            if e["entered"]:
                entered = e["t"]
            elif entered is not None:
                safe_t += e["t"] - entered
                entered = None
    sw = summary.get("switching") or {}
    det = [c.get("detection_delay_s") for c in sw.get("changes", [])]
    return {
        "arm": label, "phase": f"{name} ({t} s)", "kind": kind,
        "completed": code == 0 and summary["stop"]["reason"] == "horizon",
        "refused": sum(e["kind"] == "controller:sensor-invalid" for e in events),
        "safe": safe_t,
        "detections": ", ".join("never" if x is None else f"{1e3 * x:.0f}" for x in det),
        "false": sw.get("false_alarms"),
        "err": 100.0 * (m - truth) / scale,
        "tip": tip,
    }


def summary_grasp(events):
    for e in events:
        if e["kind"] == "payload-attach":
            return e["mass"]
    return 1.0


def table(rows):
    out = ["| arm | phase (fault at) | fault | run | refused stretches | safe mode, ms | "
           "detections, ms | false alarms | mass error 2 s after, % | tip error max from the fault to 2 s after, mm |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tip = "-" if r["tip"] is None else f"{r['tip']:.2f}"
        out.append(
            f"| {r['arm']} | {r['phase']} | {r['kind']} | "
            f"{'horizon' if r['completed'] else 'STOPPED'} | {r['refused']} | "
            f"{1e3 * r['safe']:.0f} | {r['detections']} | {r['false']} | "
            f"{r['err']:+.2f} | {tip} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sacm", default="target/release/sacm")
    ap.add_argument("--out", default="out/faults")
    ap.add_argument("--doc", default="docs/FAULTS.md")
    a = ap.parse_args()
    rows = []
    for arm in ARMS:
        for phase in arm[3]:
            for kind, magnitude, joint in KINDS:
                rows.append(case(a.sacm, a.out, arm, phase, kind, magnitude, joint))
                print(rows[-1], file=sys.stderr)
    doc = open(a.doc).read()
    head, rest = doc.split("<!-- fault-table -->", 1)
    _, tail = rest.split("<!-- /fault-table -->", 1)
    open(a.doc, "w").write(
        head + "<!-- fault-table -->\n" + table(rows) + "\n<!-- /fault-table -->" + tail)


if __name__ == "__main__":
    main()
