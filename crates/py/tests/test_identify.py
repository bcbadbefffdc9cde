"""sacm.identify and sacm.replay against the command line: the same report and the same
replay, on a log written by a run (known truth)."""

import json
import subprocess

import pytest

import sacm


@pytest.fixture(scope="module")
def ur5_log(tmp_path_factory, repo):
    """A 12-s UR5 run with a 1.5 kg payload attached at t = 0 and realistic sensors; its
    log.parquet."""
    out = tmp_path_factory.mktemp("ur5")
    sacm.run(
        "switching-cycle",
        {
            "model.name": str(repo / "models/urdf/ur5/ur5.urdf"),
            "duration": 12.0,
            "event": [{"kind": "attach", "t": 0.0, "name": "box", "mass": 1.5,
                       "position": [0.03, -0.02, 0.05]}],
            "sensors.kind": "realistic",
            "output.plots": False,
        },
        out=str(out),
    )
    return out / "log.parquet"


def test_identify_is_the_command_lines(tmp_path, repo, sacm_bin, ur5_log):
    urdf = str(repo / "models/urdf/ur5/ur5.urdf")
    py = sacm.identify(urdf, str(ur5_log), estimate="payload", out=str(tmp_path / "py"))
    subprocess.run([sacm_bin, "identify", "--model", urdf, "--log", str(ur5_log),
                    "--estimate", "payload", "--out", str(tmp_path / "cli")], check=True,
                   capture_output=True)
    cli = json.loads((tmp_path / "cli" / "identification.json").read_text())
    assert py == cli
    assert json.loads((tmp_path / "py" / "identification.json").read_text()) == cli
    assert (tmp_path / "py" / "ur5.identified.urdf").read_text() == \
        (tmp_path / "cli" / "ur5.identified.urdf").read_text()
    mass = next(b for b in py["base_parameters"] if b["name"] == "payload.m")
    # The payload's mass within 5 of its standard deviations.
    assert abs(mass["value"] - 1.5) <= 5 * mass["std"]


def test_replay_is_the_command_lines(tmp_path, repo, sacm_bin):
    run = sacm.run("switching-cycle", {"output.plots": False}, out=str(tmp_path / "run"))
    log = str(tmp_path / "run" / "log.parquet")
    r = sacm.replay("switching-cycle", "thesis-arm-5.40", log, set={"output.plots": False})
    switches = [e["t"] for e in run.events if e["kind"] == "controller:switch"]
    assert r["summary"]["switch_times"] == switches
    subprocess.run([sacm_bin, "replay", "switching-cycle", "--model", "thesis-arm-5.40",
                    "--log", log, "--set", "output.plots=false", "--out", str(tmp_path / "cli")],
                   check=True, capture_output=True)
    cli = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert r["summary"] == cli
    assert r["timeseries"].num_rows == run.timeseries.num_rows
    assert "detect_threshold" in r["timeseries"].column_names


def test_bad_options_raise_value_errors(repo, ur5_log):
    urdf = str(repo / "models/urdf/ur5/ur5.urdf")
    with pytest.raises(ValueError, match="friction"):
        sacm.identify(urdf, str(ur5_log), friction="sticky")
    with pytest.raises(ValueError, match="torque_scale"):
        sacm.identify(urdf, str(ur5_log), torque_scale=-1.0)
    # A 6-joint log for a 3-joint arm: the extra joint's column is named.
    with pytest.raises(ValueError, match="q4"):
        sacm.identify("thesis-arm", str(ur5_log))
