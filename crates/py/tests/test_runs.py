"""Runs and sweeps from Python against the command line: the same summary, events, time
series and folder as `sacm run`, the same results table as `sacm sweep`, on a local engine
and on a Ray cluster of two nodes started here."""

import json
import os
import subprocess

import numpy as np
import pyarrow.parquet as pq
import pytest

import sacm

SWEEP = """
name = "py-small"
scenario = "pd-regulation"
set = ["duration=1.0", "output.plots=false"]

[[axis]]
key = "seed"
range = { from = 1, to = 3 }

[[axis]]
key = "controller.kp"
values = [[400.0, 400.0, 400.0], [100.0, 100.0, 100.0]]
"""


def test_a_run_is_the_command_lines_run(tmp_path, sacm_bin):
    cli = tmp_path / "cli"
    subprocess.run([sacm_bin, "run", "switching-cycle", "--set", "seed=3", "--out", str(cli)],
                   check=True, capture_output=True)
    py = tmp_path / "py"
    r = sacm.run("switching-cycle", set={"seed": 3}, out=str(py))
    assert r.completed and r.stop == "horizon"
    assert r.summary == json.load(open(cli / "summary.json"))
    assert r.events == json.load(open(cli / "events.json"))
    theirs = pq.read_table(cli / "timeseries.parquet")
    assert r.timeseries.schema.equals(theirs.schema, check_metadata=True)
    for c in theirs.column_names:  # NaN where a value does not apply (not equal to itself)
        assert np.array_equal(r.timeseries.column(c).to_numpy(), theirs.column(c).to_numpy(),
                              equal_nan=True), c
    assert r.scenario["seed"] == 3 and r.scenario["controller"]["kind"] == "supervisor"
    # The folder is the command line's, file for file (the figures included).
    names = sorted(os.listdir(cli))
    assert sorted(os.listdir(py)) == names
    for f in names:
        assert (py / f).read_bytes() == (cli / f).read_bytes(), f
    df = r.timeseries.to_pandas()
    assert df["t"].iloc[-1] == pytest.approx(24.0)
    assert r.timeseries.schema.field("tau1").metadata[b"unit"] == b"N m"


def test_a_streamed_run_is_the_command_lines_run(tmp_path, sacm_bin):
    cli = tmp_path / "cli"
    subprocess.run([sacm_bin, "run", "switching-cycle", "--set", "seed=3", "--set",
                    "output.record_every=5", "--out", str(cli)], check=True, capture_output=True)
    py = tmp_path / "py"
    r = sacm.run("switching-cycle", set={"seed": 3, "output.record_every": 5}, out=str(py),
                 stream=True)
    assert r.completed and r.summary == json.load(open(cli / "summary.json"))
    names = sorted(os.listdir(cli))
    assert sorted(os.listdir(py)) == names
    for f in names:
        assert (py / f).read_bytes() == (cli / f).read_bytes(), f
    # The time series is the folder's file: every 5th of the 24001 instants.
    assert r.timeseries.num_rows == 4801
    assert r.timeseries.column("t").to_numpy()[1] == pytest.approx(0.005)
    with pytest.raises(ValueError, match="stream"):
        sacm.run("ct-tracking", stream=True)


def test_a_list_of_sets_and_a_diverging_run(tmp_path):
    # A divergence bound the regulation's first motion exceeds.
    r = sacm.run("pd-regulation", set=["limits.max_velocity=0.05"])
    assert not r.completed and "diverged" in r.stop and r.summary["stop"]["reason"] == "diverged"
    # What was computed up to then: the rows end at the stop.
    t = r.timeseries.column("t").to_numpy()
    assert len(t) >= 1 and t[-1] <= r.summary["stop"]["t"] < r.scenario["duration"]


def test_bad_runs_raise_value_errors_naming_the_key():
    with pytest.raises(ValueError, match="nope"):
        sacm.run("nope")
    with pytest.raises(ValueError, match="duration"):
        sacm.run("pd-regulation", set={"duration": -1.0})
    with pytest.raises(ValueError, match="set is"):
        sacm.run("pd-regulation", set=42)


def test_the_scenarios_are_listed():
    ls = sacm.list_scenarios()
    names = [s["name"] for s in ls]
    assert "switching-cycle" in names and "5.7.2" in names
    assert [s["name"] for s in ls if s["default"]] == ["switching-cycle"]


def test_reproduce_is_the_command_lines(tmp_path, sacm_bin):
    cli = tmp_path / "cli"
    subprocess.run([sacm_bin, "reproduce", "--quick", "--out", str(cli)], check=True,
                   capture_output=True)
    r = sacm.reproduce(out=str(tmp_path / "py"), quick=True)
    assert r["errors"] == [] and r["runs"] == 2 * len({e for e in
                                                        r["figures"].column("experiment").to_pylist()})
    for f in ("reproduction.json", "REPRODUCTION.md"):
        assert (tmp_path / "py" / f).read_bytes() == (cli / f).read_bytes(), f
    assert r["figures"].to_pylist() == json.load(open(cli / "reproduction.json"))


def test_a_local_sweep_is_the_command_lines_table(tmp_path, sacm_bin):
    f = tmp_path / "small.toml"
    f.write_text(SWEEP)
    out = tmp_path / "cli"
    subprocess.run([sacm_bin, "sweep", str(f), "--out", str(out)], check=True,
                   capture_output=True)
    cli = pq.read_table(out / "results.parquet")
    local = sacm.sweep(str(f))
    assert local.num_rows == 6
    assert local.equals(cli)
    assert local.column_names[:4] == ["case", "case_id", "seed", "controller.kp"]
    assert set(local.column("status").to_pylist()) == {"ok"}


@pytest.fixture(scope="module")
def ray_cluster():
    """A Ray cluster on this machine: a head and a worker node, each its own raylet and
    processes (Ray's own multi-node test cluster), shut down after the tests."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray  # scripts/test_python.sh installs it: a missing Ray fails, not skips
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True,
                      head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1)
        ray.init(address=cluster.address)
        yield ray
    finally:
        ray.shutdown()
        cluster.shutdown()


def test_a_ray_sweep_is_the_local_table(tmp_path, ray_cluster):
    assert len(ray_cluster.nodes()) == 2
    f = tmp_path / "small.toml"
    f.write_text(SWEEP)
    on_ray = sacm.sweep(str(f), engine="ray")
    assert on_ray.equals(sacm.sweep(str(f)))


def test_a_bad_engine_is_a_value_error(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SWEEP)
    with pytest.raises(ValueError, match="engine is 'spark'"):
        sacm.sweep(str(f), engine="spark")
