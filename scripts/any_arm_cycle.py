#!/usr/bin/env python3
"""The built-in switching cycle on every committed arm with nothing but its model named.

For each arm: `sacm run switching-cycle --set model.name=...` (plus the gripper lock an arm
needs), then two baselines on the same trajectory: computed torque with the a priori model
(exact until the grasp, wrong after it: the failure the supervisor exists for) and
computed torque with the exact model and no payload events (the tracking floor). Reads the
run directories and prints a markdown table: the stop, the detections, false alarms, the
payload estimate at each return to adaptive mode against the truth, and the tip RMS errors.

    python3 scripts/any_arm_cycle.py [--sacm target/release/sacm] [--out /tmp/any-arm] [--set K=V]...
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys

ARMS = [
    ("Panda", "models/urdf/panda/panda.urdf",
     ['model.lock=[{joint="panda_finger_joint1",value=0.02},{joint="panda_finger_joint2",value=0.02}]']),
    ("UR5", "models/urdf/ur5/ur5.urdf", []),
    ("UR10", "models/urdf/ur10/ur10.urdf", []),
    ("xArm7", "models/urdf/xarm7/xarm7.urdf", []),
    ("Z1", "models/urdf/z1/z1.urdf", ['model.lock=[{joint="jointGripper",value=0.0}]']),
    ("Jaco2", "models/urdf/kinova_j2s6s200/kinova_j2s6s200.urdf", []),
    ("PUMA 560", "puma560", []),
]


def run(sacm, out, sets):
    args = [sacm, "run", "switching-cycle", "--out", out, "--set", "output.csv=true"]
    for s in sets:
        args += ["--set", s]
    p = subprocess.run(args, capture_output=True, text=True)
    summary = os.path.join(out, "summary.json")
    if not os.path.exists(summary):
        return None, (p.stderr or p.stdout).strip().splitlines()[-1:]
    return json.load(open(summary)), p.stdout


def payload_truth(scenario_toml):
    """(mass, position) of the first attach event of the resolved scenario."""
    import tomllib
    s = tomllib.load(open(scenario_toml, "rb"))
    for e in s.get("event", []):
        if e["kind"] == "attach":
            return e["mass"], e["position"]
    return None, None


def estimates_at_returns(out):
    ev = json.load(open(os.path.join(out, "events.json")))
    rows = list(csv.DictReader(open(os.path.join(out, "timeseries.csv"))))
    if len(rows) < 2:
        return None
    t0 = float(rows[0]["t"])
    dt = float(rows[1]["t"]) - t0
    res = []
    for e in ev:
        if e.get("to") != "adaptive":
            continue
        k = min(int(round((e["t"] - t0) / dt)), len(rows) - 1)
        x = rows[k]
        if "hat_payload.m" not in x:
            return None
        m = float(x["hat_payload.m"])
        mc = [float(x["hat_payload.mc_" + a]) for a in "xyz"]
        res.append((e["t"], m, mc))
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sacm", default="target/release/sacm")
    ap.add_argument("--out", default="/tmp/any-arm")
    ap.add_argument("--set", action="append", default=[], help="an extra --set for every run")
    a = ap.parse_args()
    print("| arm | stop | grasp detected | drop detected | false alarms | after the grasp: mass (truth), com error | after the drop: mass | tip RMS supervisor | CT a priori | CT exact, no events |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, model, extra in ARMS:
        base = [f'model.name="{model}"'] + extra + a.set
        tag = name.replace(" ", "_")
        out = os.path.join(a.out, tag)
        s, log = run(a.sacm, out, base)
        if s is None:
            print(f"| {name} | refused: {' '.join(log)} | | | | | | | | |")
            continue
        st = s["stop"]
        stop = "horizon" if st["reason"] == "horizon" else f"stopped at {st['t']:.3f} s: {st['detail']}"
        sw = s.get("switching") or {}
        ch = sw.get("changes", [])

        def det(i):
            if i >= len(ch) or ch[i].get("detection_delay_s") is None:
                return "never"
            return f"{1000 * ch[i]['detection_delay_s']:.0f} ms"
        m_true, p_true = payload_truth(os.path.join(out, "scenario.toml"))
        ests = estimates_at_returns(out) or []
        grasp = [e for e in ests if 8.0 < e[0] < 16.0]
        drop = [e for e in ests if e[0] > 16.0]
        if grasp and m_true:
            _, m, mc = grasp[0]
            c = [x / m for x in mc] if abs(m) > 1e-9 else [math.nan] * 3
            dc = math.dist(c, p_true)
            g = f"{m:.4f} kg ({m_true:.4f}, {100 * (m - m_true) / m_true:+.2f} %), {1000 * dc:.1f} mm"
        else:
            g = "no return"
        d = f"{drop[0][1]:.4f} kg ({100 * drop[0][1] / m_true:.2f} % of the grasp)" if drop and m_true else "no return"
        tip = s["tip_error_mm"]["rms"]
        ct, _ = run(a.sacm, out + "-ct", base + ['controller={kind="computed-torque"}'])
        ct0, _ = run(a.sacm, out + "-ct0", base + ['controller={kind="computed-torque"}', "event=[]"])
        f = lambda r: f"{r['tip_error_mm']['rms']:.2f} mm" if r else "refused"
        print(f"| {name} | {stop} | {det(0)} | {det(1)} | {sw.get('false_alarms', 'n/a')} | {g} | {d} | {tip:.2f} mm | {f(ct)} | {f(ct0)} |")


if __name__ == "__main__":
    sys.exit(main())
