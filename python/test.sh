#!/usr/bin/env bash
# The Python package's tests: builds the package (python/, boomlab._core) into a virtual
# environment with `maturin develop` (the dev profile, in the crate's target folder, so that
# it reuses the test build of boomlab), then runs pytest on python/tests against the boomlab
# binary of the same build. Extra arguments go to pytest.
#
#   python/test.sh [-k NAME] …
#
# The environment is $BOOMLAB_VENV (default: $CARGO_TARGET_DIR/python-venv), made on first use
# with the pinned packages of python/requirements-test.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
venv="${BOOMLAB_VENV:-$CARGO_TARGET_DIR/python-venv}"
[[ -x "$venv/bin/python" ]] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
# The binary the results are compared with, and the FMU's library `boomlab fmu` packs.
cargo build --locked --bin boomlab
cargo build --locked -p boomlab-fmu
VIRTUAL_ENV="$venv" "$venv/bin/maturin" develop --locked --quiet --manifest-path python/Cargo.toml
BOOMLAB_BIN="${BOOMLAB_BIN:-$CARGO_TARGET_DIR/debug/boomlab}" "$venv/bin/python" -m pytest python/tests -q "$@"
