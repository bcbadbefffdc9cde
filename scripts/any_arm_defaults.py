#!/usr/bin/env python3
"""Every controller and estimator on every committed arm with nothing but the model and the
controller's kind given (issue "Any arm"): a 10 s run on the arm's default exciting
trajectory per case; prints a markdown table of where each run stopped and its tip RMS.

    python3 scripts/any_arm_defaults.py [--sacm target/release/sacm] [--out /tmp/any-arm-defaults]
"""

import argparse
import json
import os
import subprocess

from any_arm_cycle import ARMS

CASES = [
    ("PD", 'kind = "pd"'),
    ("PD + torque estimator", 'kind = "pd"\n[controller.estimator]\nkind = "torque"'),
    ("PD + energy estimator", 'kind = "pd"\n[controller.estimator]\nkind = "energy"\nestimate = "payload"'),
    ("computed torque", 'kind = "computed-torque"'),
    ("thesis law", 'kind = "adaptive"\nlaw = "thesis"'),
    ("Craig-Hsu-Sastry", 'kind = "adaptive"\nlaw = "craig-hsu-sastry"'),
    ("Slotine-Li", 'kind = "adaptive"\nlaw = "slotine-li"'),
    ("composite", 'kind = "adaptive"\nlaw = "composite"'),
    ("supervisor", 'kind = "supervisor"'),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sacm", default="target/release/sacm")
    ap.add_argument("--out", default="/tmp/any-arm-defaults")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    print("| arm | " + " | ".join(c[0] for c in CASES) + " |")
    print("|---" * (len(CASES) + 1) + "|")
    for arm, model, sets in ARMS:
        cells = []
        for k, (case, controller) in enumerate(CASES):
            d = os.path.join(a.out, f"{arm.replace(' ', '_')}-{k}")
            path = os.path.abspath(model) if model.endswith(".urdf") else model
            toml = f'name = "defaults"\nduration = 10.0\n[model]\nname = "{path}"\n[controller]\n{controller}\n'
            f = d + ".toml"
            open(f, "w").write(toml)
            args = [a.sacm, "run", f, "--out", d]
            for s in sets:
                args += ["--set", s]
            p = subprocess.run(args, capture_output=True, text=True)
            sp = os.path.join(d, "summary.json")
            if not os.path.exists(sp):
                msg = (p.stderr or p.stdout).strip().splitlines()
                cells.append("refused: " + (msg[0][:80] if msg else "?"))
                continue
            s = json.load(open(sp))
            stop = s["stop"]
            rms = s["tip_error_mm"].get("rms")
            if stop["reason"] == "horizon":
                cells.append(f"{rms:.3g} mm" if rms is not None else "horizon")
            else:
                cells.append(f"stopped {stop['t']:.3f} s")
        print(f"| {arm} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
