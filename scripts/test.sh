#!/usr/bin/env bash
# Every test the project has, in one command (README.md; .ci/run calls it): the Rust
# workspace's tests, then the Python package's. The package is installed as a user installs
# it (`pip install ./crates/py`: an isolated build, maturin from PyPI) into a virtual environment under target/
# (SACM_VENV to choose another), with the pinned test requirements from PyPI; then pytest.
# Needs the Rust toolchain and python3 (3.9 or later) with pip and venv.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== cargo test --workspace --release"
cargo test --workspace --release
cargo build --release -q -p sacm # the command line the Python tests compare against
venv=${SACM_VENV:-target/py-venv}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
venv=$(cd "$venv" && pwd)
py="$venv/bin/python"
echo "== the Python package ($("$py" --version)) in $venv"
"$py" -m pip install -q --disable-pip-version-check -r crates/py/requirements-test.txt
"$py" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps ./crates/py
echo "== pytest crates/py/tests"
SACM_BIN="$PWD/target/release/sacm" "$py" -m pytest -q crates/py/tests
