#!/usr/bin/env bash
# Opens a boomlab recording in the Rerun viewer (installed on first use by setup.sh).
#   viewer/open.sh [FILE.rrd]    default: runs/hiab_path_sfc_mems/recording.rrd
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
file="${1:-$here/../runs/hiab_path_sfc_mems/recording.rrd}"
[ -f "$file" ] || { echo "error: $file: no such recording (run \`cargo run --release -- run\` first)" >&2; exit 2; }
rerun="$(command -v rerun || "$here/setup.sh")"
exec "$rerun" "$file"
