"""sacm: switching adaptive control of manipulators, from Python.

The library itself (a Rust core), not a wrapper around the command line:

- ``sacm.Model``: an arm from a URDF, a DH table or a built-in, its inertial parameters and
  payloads, and its dynamics (RNEA, CRBA, ABA, gravity, Coriolis, regressors, energies,
  kinematics) on one state or a batch of states;
- ``sacm.Supervisor``, ``sacm.PD``, ``sacm.ComputedTorque``, ``sacm.Adaptive``: the
  controllers stepped in your own loop (a simulator, MuJoCo, a real arm);
- ``sacm.TorqueEstimator``, ``sacm.EnergyEstimator``: the on-line estimators alone;
- ``sacm.Scenario``: a scenario resolved as ``sacm run`` resolves it, for your own loop
  (its arm, reference, start, period and controller);
- ``sacm.run``, ``sacm.list_scenarios``, ``sacm.sweep``, ``sacm.reproduce``: scenario runs,
  sweeps and the thesis's experiments as tables;
- ``sacm.identify``, ``sacm.replay``: a robot log's identification (base parameters, friction,
  offsets, a physically consistent fit, the identified URDF) and the supervisor's estimator
  and detector replayed over it (docs/IDENTIFICATION.md).

Units are SI throughout (rad, m, kg, N m, s). Configuration keywords are the scenario files'
keys (docs/SCENARIOS.md), nested sections as dicts; every default is the core's. Bad input
raises ``ValueError`` naming the field, its value and what was expected.
"""

from __future__ import annotations

import io as _io
from typing import Any, Dict, List, Optional, Union

from . import _sacm
from ._sacm import (
    Adaptive,
    ComputedTorque,
    EnergyEstimator,
    Model,
    PD,
    Scenario,
    Supervisor,
    TorqueEstimator,
    __version__,
    list_scenarios,
)

__all__ = [
    "Adaptive",
    "ComputedTorque",
    "EnergyEstimator",
    "Model",
    "PD",
    "Run",
    "Scenario",
    "Supervisor",
    "TorqueEstimator",
    "identify",
    "list_scenarios",
    "replay",
    "reproduce",
    "run",
    "sweep",
    "__version__",
]


def _table(parquet_bytes: bytes):
    """The Parquet bytes the core wrote, as a ``pyarrow.Table``."""
    import pyarrow.parquet as pq

    # Single-threaded: pyarrow 26 can abort at interpreter exit after a threaded read from
    # a Python file object (seen here); these tables decode in milliseconds anyway.
    return pq.read_table(_io.BytesIO(parquet_bytes), use_threads=False)


class Run:
    """A finished scenario run.

    Attributes:
        timeseries: ``pyarrow.Table``, one row per control instant, one ``float64`` column
            per recorded signal (``t`` s, ``q1`` rad, ``tau1`` N m, ...; each field's
            ``unit`` metadata says), as ``timeseries.parquet``. ``.to_pandas()`` and
            ``polars.from_arrow`` work on it.
        summary: dict, the run's ``summary.json`` (metrics, switching, payload).
        events: list of dicts (``t``, ``kind``, ``detail`` and typed fields).
        scenario: dict, the resolved scenario (every default spelled out).
        stop: str, why the run ended; ``completed``: it ran to its horizon.
        out: the folder written, or None.
    """

    def __init__(self, raw: Dict[str, Any]):
        self._bytes = raw["timeseries"]
        self._table = None
        self.summary: Dict[str, Any] = raw["summary"]
        self.events: List[Dict[str, Any]] = raw["events"]
        self.scenario: Dict[str, Any] = raw["scenario"]
        self.stop: str = raw["stop"]
        self.completed: bool = raw["completed"]
        self.out: Optional[str] = raw["out"]

    @property
    def timeseries(self):
        if self._table is None:
            if self._bytes is None:
                # A streamed run: its time series is the folder's file, memory-mapped.
                import os
                import pyarrow.parquet as pq

                self._table = pq.read_table(os.path.join(self.out, "timeseries.parquet"), memory_map=True)
            else:
                self._table = _table(self._bytes)
        return self._table

    def __repr__(self) -> str:
        return f"sacm.Run({self.scenario.get('name')!r}, {self.stop}, {self.timeseries.num_rows} rows)"


def run(
    name_or_path: str,
    set: Optional[Union[Dict[str, Any], List[str]]] = None,
    out: Optional[str] = None,
    stream: bool = False,
) -> Run:
    """Runs a scenario: a built-in name (``sacm.list_scenarios()``), a thesis experiment id
    or a scenario TOML path, with ``set`` overrides (``{"seed": 5, "disturbance.fraction":
    0.1}`` or ``["seed=5"]``, as ``sacm run --set``). ``out``: also write the run's folder
    (``summary.json``, ``events.json``, ``timeseries.parquet``, figures) as ``sacm run
    --out`` does. ``stream`` (needs ``out``): the run streams its time series into the
    folder as it goes, as ``sacm run`` does, so a long run's memory does not grow with its
    horizon; ``timeseries`` then reads the folder's file. A run that diverges returns what
    it computed (``completed`` False)."""
    return Run(_sacm.run(name_or_path, set, out, stream))


def reproduce(out: Optional[str] = None, quick: bool = False) -> Dict[str, Any]:
    """Every thesis experiment, run faithful (the thesis's algorithms as written) and
    default (ours), as ``sacm reproduce``: each run's folder, ``reproduction.json`` and
    ``REPRODUCTION.md`` under ``out`` (default ``out/reproduce``); ``quick``: one experiment
    per group and no plots. Returns a dict: ``figures`` (``pyarrow.Table``, one row per
    reported figure: section, experiment, quantity, unit, thesis, faithful, default, better,
    why), ``runs``, ``errors`` (runs that failed or stopped early), ``report`` (the path of
    REPRODUCTION.md), ``out``."""
    import pyarrow as pa

    r = _sacm.reproduce(out, quick)
    r["figures"] = pa.Table.from_pylist(r["figures"])
    return r


def _ray_case(case: str, success: str) -> str:
    from . import _sacm as core

    return core.run_case_json(case, success)


def sweep(path: str, engine: str = "local", jobs: Optional[int] = None, address: Optional[str] = None):
    """Runs a sweep file (docs/SWEEPS.md) and returns its results table (``pyarrow.Table``,
    one row per case: the axes, ``status``, ``reason``, the ``cycle.*`` columns and every
    summary figure), the table ``sacm sweep`` writes to ``results.parquet``.

    engine: ``"local"`` (this machine's cores, ``jobs`` threads) or ``"ray"`` (each case a
    Ray task on the cluster at ``address``, default: the one ``ray.init()`` finds or
    starts); both give the same table."""
    if engine == "local":
        return _table(_sacm.sweep_local(path, jobs))
    if engine == "ray":
        import ray

        cases, success, axes = _sacm.sweep_plan(path)
        if not ray.is_initialized():
            ray.init(address=address)
        task = ray.remote(_ray_case)
        rows = ray.get([task.remote(c, success) for c in cases])
        return _table(_sacm.sweep_table(rows, axes))
    raise ValueError(f"engine is {engine!r}, expected 'local' or 'ray'")


def identify(model: str, log: str, **options: Any) -> Dict[str, Any]:
    """Identifies ``model``'s base parameters, joint friction and torque offsets from the
    robot log ``log`` (CSV or Parquet: ``t``, ``q1..``, optionally ``qd1..``, ``tau1..``), as
    ``sacm identify``: zero-phase filtered differentiation, weighted batch least squares,
    held-out residuals against the raw torques, and a physically consistent fit. Returns
    ``identification.json``'s value as a dict (``test_residual_rms``,
    ``consistent_test_residual_rms``, ``model_residual_rms``, ``base_parameters``, ...).

    Keywords (defaults as the command's): ``lock`` (``{"joint": value}``), ``estimate``
    (``"all"``, ``"last-body"``, ``"payload"`` or body names separated by commas),
    ``friction`` (``"viscous+coulomb"``, ``"viscous"``, ``"coulomb"``, ``"none"``),
    ``offsets``, ``train`` (0.5), ``cutoff`` (``"auto"``, ``"none"`` or Hz as a string),
    ``order`` (4), ``consistent``, ``columns`` (``{"log name": "q1"}``), ``degrees``,
    ``torque_scale``, ``time_scale``, ``torque_timing`` (``"sampled"`` or
    ``"zero-order-hold"``), ``out`` (a folder: also write the report, the identified URDF and
    the torque plots)."""
    return _sacm.identify(model, log, **options)


def replay(scenario: str, model: str, log: str, **options: Any) -> Dict[str, Any]:
    """Runs ``scenario``'s controller (the supervisor's estimator and change detector) open
    loop over the robot log ``log`` for the arm ``model``, as ``sacm replay``. Returns a dict:
    ``timeseries`` (``pyarrow.Table``: the log's signals, the would-be command, ``mode``,
    ``detect_signal``, ``detect_threshold``, the ``hat_*`` estimates), ``events`` and
    ``summary`` (switch times, final estimate).

    Keywords: ``lock``, ``set`` (scenario overrides, as ``sacm.run``), ``reference``
    (``"log"``: the log's ``q_d``, ``qd_d``, ``qdd_d``; ``"scenario"``: the scenario's
    trajectory), and the log options of :func:`identify`."""
    r = _sacm.replay(scenario, model, log, **options)
    r["timeseries"] = _table(r["timeseries"])
    return r
