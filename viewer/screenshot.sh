#!/usr/bin/env bash
# Saves a picture of the native Rerun viewer showing a recording, without a display:
#   viewer/screenshot.sh [FILE.rrd] [OUT.png]
# defaults: runs/hiab_path_sfc_mems/recording.rrd and viewer/screenshot.png.
# `boomlab compare --out DIR` then `viewer/screenshot.sh DIR/compare.rrd OUT.png` for the four runs.
# Needs Xvfb and a software Vulkan driver (Debian: apt-get install xvfb xauth mesa-vulkan-drivers).
# The viewer: $BOOMLAB_VIEWER, else `rerun` on PATH, else the pinned one viewer/setup.sh installs;
# the Python beside it (its rerun-sdk) runs viewer/screenshot.py, which waits until the picture
# settles (the file loaded, the plots fitted, the start-up notices gone).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
file="${1:-$here/../runs/hiab_path_sfc_mems/recording.rrd}"
out="${2:-$here/screenshot.png}"
[ -f "$file" ] || { echo "error: $file: no such recording" >&2; exit 2; }
command -v xvfb-run >/dev/null || { echo "error: xvfb-run not found (apt-get install xvfb xauth mesa-vulkan-drivers)" >&2; exit 2; }
rerun="${BOOMLAB_VIEWER:-$(command -v rerun || "$here/setup.sh")}"
python="$(dirname "$rerun")/python"
[ -x "$python" ] || python=python3
rm -f "$out"
xvfb-run -a -s "-screen 0 1920x1080x24" \
    timeout 330 "$python" "$here/screenshot.py" "$rerun" "$file" "$out" >/dev/null || true
[ -s "$out" ] || { echo "error: $out: the viewer wrote no screenshot" >&2; exit 1; }
echo "wrote $out"
