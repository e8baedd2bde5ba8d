#!/usr/bin/env bash
# Installs the pinned Rerun viewer into a virtual environment (default ~/.cache/boomlab-viewer)
# and prints the path of its `rerun` executable. Idempotent.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${BOOMLAB_VIEWER_VENV:-$HOME/.cache/boomlab-viewer}"
if ! "$venv/bin/rerun" --version 2>/dev/null | grep -q "0.36.3"; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi
echo "$venv/bin/rerun"
