#!/usr/bin/env python3
"""A run read into pandas and plotted: the built-in switching cycle (`sacm.run`), its time
series as a DataFrame, the tip error with the supervisor's mode shaded, and the payload
estimate against the truth.

    pip install ./crates/py pandas matplotlib
    python python/examples/run_to_pandas.py [OUT.png]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import sacm  # noqa: E402


def plot(path="switching-cycle.png", scenario="switching-cycle"):
    run = sacm.run(scenario)
    df = run.timeseries.to_pandas().set_index("t")
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    ax1.plot(df.index, df["tip_error"], lw=0.8, label="tip error")
    pd_mode = df["mode"] == 0
    ax1.fill_between(df.index, 0, df["tip_error"].max(), where=pd_mode, color="0.9",
                     label="PD mode")
    ax1.set_ylabel("mm")
    ax1.legend(loc="upper right")
    mass = [c for c in df.columns if c.startswith("hat_") and c.endswith(".m")][0]
    ax2.plot(df.index, df[mass], label="estimate")
    ax2.plot(df.index, df["true_" + mass[len("hat_"):]], "--", label="truth")
    ax2.set_ylabel(mass[len("hat_"):] + " (kg)")
    ax2.set_xlabel("t (s)")
    ax2.legend(loc="upper right")
    fig.suptitle(f"{scenario}: {run.summary['switching']['to_pd']} detections")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return run, df


if __name__ == "__main__":
    run, df = plot(*(sys.argv[1:2] or []))
    print(df[["tip_error", "mode"]].describe())
    for c in run.summary["switching"]["changes"]:
        print(f"{c['kind']} at {c['t']} s: detected after {1e3 * c['detection_delay_s']:.0f} ms")
