#!/usr/bin/env bash
# Every test: the crate's (cargo test) and the Python package's (python/test.sh, which builds
# the package into a virtual environment first). What .ci/run calls.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --locked --all-targets
python/test.sh
