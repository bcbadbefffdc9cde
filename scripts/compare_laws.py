#!/usr/bin/env python3
"""Runs every adaptive built-in with each law and every PD + LS built-in with each estimator
form (same scenario, same seed, same disturbance), and prints Markdown tables of the
summaries. Usage: python3 scripts/compare_laws.py [path/to/sacm] (default: target/release/sacm).
"""
import json
import subprocess
import sys
import tempfile

SACM = sys.argv[1] if len(sys.argv) > 1 else "target/release/sacm"
LAWS = ["thesis", "craig-hsu-sastry", "slotine-li", "composite"]
FORMS = [
    ("energy, thesis form", "energy", "thesis", "none"),
    ("energy, exact increments", "energy", "increments", "none"),
    ("energy + Coulomb columns", "energy", "increments", "coulomb"),
    ("torque", "torque", "increments", "none"),
    ("torque + Coulomb columns", "torque", "increments", "coulomb"),
]


def run(name, sets):
    with tempfile.TemporaryDirectory() as d:
        args = [SACM, "run", name, "--out", d, "--set", "output.plots=false",
                "--set", "output.csv=false", "--set", "output.parquet=false"]
        for s in sets:
            args += ["--set", s]
        p = subprocess.run(args, capture_output=True, text=True)
        try:
            return json.load(open(f"{d}/summary.json"))
        except FileNotFoundError:
            sys.exit(f"{name} {sets}: {p.stderr}")


def mass(s):
    ms = [i for i in s["identification"] if i["unit"] == "kg"]
    return ms[-1] if ms else None


def row(label, s):
    m = mass(s)
    t = "stopped" if s["stop"]["reason"] != "horizon" else ""
    idt = "-" if (m is None or m["identification_time_s"] is None) else f"{m['identification_time_s']:.2f}"
    est = "-" if m is None else f"{m['estimate']:.2f} ({m['truth']:.2f})"
    err = "-" if m is None else f"{m['steady_error_mean']:+.3f} ± {m['steady_error_spread']:.3f}"
    g = s["controller_counters"]["guard_actions"]
    return (f"| {label} | {s['tip_error_mm']['rms']:.2f} | {s['steady_state']['tip_error_mean_mm']:.2f} "
            f"| {est} | {idt} | {err} | {g} {t}|")


def main():
    names = [l.split()[0] for l in subprocess.run([SACM, "list"], capture_output=True,
                                                   text=True).stdout.splitlines() if l.strip()]
    head = ("| {} | tip RMS mm | steady tip mm | final mass kg (truth) | id. time s | "
            "steady mass error kg | guard |\n|---|---:|---:|---:|---:|---:|---:|")
    for n in [n for n in names if n.startswith("adaptive-")]:
        print(f"\n**{n}**\n\n" + head.format("law"))
        for law in LAWS:
            print(row(law, run(n, [f'controller.law="{law}"'])))
    for n in [n for n in names if n.startswith("pd-ls-")]:
        print(f"\n**{n}**\n\n" + head.format("estimator"))
        for label, k, d, f in FORMS:
            print(row(label, run(n, [f'controller.estimator.kind="{k}"',
                                     f'controller.estimator.discretisation="{d}"',
                                     f'controller.estimator.friction="{f}"'])))


main()
