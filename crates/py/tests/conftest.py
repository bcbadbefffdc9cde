"""Shared paths for the Python package's tests (run by scripts/test_python.sh, or `pytest crates/py/tests`
after `maturin develop`)."""

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def sacm_bin():
    """The command-line tool built from the same checkout (scripts/test_python.sh builds it)."""
    exe = os.environ.get("SACM_BIN") or str(REPO / "target" / "release" / "sacm")
    if not os.path.exists(exe):
        exe = shutil.which("sacm") or exe
    assert os.path.exists(exe), f"the sacm binary is not at {exe}: cargo build --release -p sacm"
    return exe
