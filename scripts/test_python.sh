#!/usr/bin/env bash
# The Python half of the README's test command (`cargo test --workspace --profile fast &&
# scripts/test_python.sh`; .ci/run runs that line): the package is installed as a user installs
# it (`pip install ./crates/py`: an isolated build, maturin from PyPI) into a virtual environment under target/
# (SACM_VENV to choose another), with the pinned test requirements from PyPI; then pytest.
# Needs the Rust toolchain and python3 (3.9 or later) with pip and venv.
set -euo pipefail
cd "$(dirname "$0")/.."
# The `fast` profile (Cargo.toml): release's optimisation, built in parallel without LTO or
# debug info; the command line the Python tests compare against, in it.
cargo build --profile fast -q -p sacm
venv=${SACM_VENV:-target/py-venv}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
venv=$(cd "$venv" && pwd)
py="$venv/bin/python"
echo "== the Python package ($("$py" --version)) in $venv"
"$py" -m pip install -q --disable-pip-version-check -r crates/py/requirements-test.txt
# The extension in the same profile (maturin's PEP 517 build takes cargo arguments from
# MATURIN_PEP517_ARGS), so it reuses the crates built above; a user's `pip install` builds
# it in release.
MATURIN_PEP517_ARGS="--profile fast" \
  "$py" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps ./crates/py
echo "== pytest crates/py/tests"
SACM_BIN="$PWD/target/fast/sacm" "$py" -m pytest -q crates/py/tests
