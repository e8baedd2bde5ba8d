#!/usr/bin/env bash
# Saves a picture of the native Rerun viewer showing a recording, without a display:
#   viewer/screenshot.sh [FILE.rrd] [OUT.png]
# defaults: runs/hiab_path_sfc_mems/recording.rrd and viewer/screenshot.png.
# Needs Xvfb and a software Vulkan driver (Debian: apt-get install xvfb xauth mesa-vulkan-drivers).
# rerun 0.36.3 exits with code 102 after `--screenshot-to`; success is judged by the file.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
file="${1:-$here/../runs/hiab_path_sfc_mems/recording.rrd}"
out="${2:-$here/screenshot.png}"
[ -f "$file" ] || { echo "error: $file: no such recording" >&2; exit 2; }
command -v xvfb-run >/dev/null || { echo "error: xvfb-run not found (apt-get install xvfb xauth mesa-vulkan-drivers)" >&2; exit 2; }
rerun="$(command -v rerun || "$here/setup.sh")"
rm -f "$out"
timeout 180 xvfb-run -a -s "-screen 0 1920x1080x24" \
    "$rerun" --screenshot-to "$out" "$file" >/dev/null 2>&1 || true
[ -s "$out" ] || { echo "error: $out: the viewer wrote no screenshot" >&2; exit 1; }
echo "wrote $out"
