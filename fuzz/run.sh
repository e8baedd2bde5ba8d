#!/usr/bin/env bash
# Seeds each fuzz target's corpus from the repository (urdf/, scenes/, the sweeps, the --set
# lines of the tests) and, if given, a folder of public URDFs (tests/corpus/check_corpus.py's
# download), then runs every target for RUNS executions (default 2.5 million each) with
# cargo-fuzz on the nightly toolchain, the library built without Rerun.
#
#   fuzz/run.sh [RUNS] [URDF_FOLDER]
#
# Needs `rustup toolchain install nightly` and `cargo install cargo-fuzz`. A crash, a hang
# (-timeout, 10 s) or an allocation over 2 GB (-rss_limit_mb) stops the target and leaves the
# input in fuzz/artifacts/<target>/; copy it to tests/fuzz_regressions/<target>/ so that
# `cargo test` (tests/fuzz_regressions.rs) keeps it fixed.
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-2500000}"
urdfs="${2:-}"
corpus=fuzz/corpus
mkdir -p "$corpus"/{urdf,scene,set,sweep}
cp urdf/*.urdf "$corpus/urdf/"
if [[ -n "$urdfs" ]]; then
  # A few hundred public robots (every file under 200 kB), named by their hash.
  list="$(mktemp)"
  find "$urdfs" -name '*.urdf' -size -200k | sort > "$list"
  head -400 "$list" | while read -r f; do
    cp "$f" "$corpus/urdf/$(sha1sum "$f" | cut -c1-16).urdf"
  done
  rm -f "$list"
fi
for s in scenes/*.toml; do
  # Scenes name their machine relative to scenes/: the target resolves it there.
  cp "$s" "$corpus/scene/"
done
cp scenes/sweeps/*.toml tests/slurm/small.toml "$corpus/sweep/" 2>/dev/null || true
sed -i 's#"\.\./\.\./scenes/#"../#' "$corpus"/sweep/small.toml
# One --set per line, as the target reads them.
grep -ho '"[a-z_.0-9]*=[^"]*"' tests/*.rs | tr -d '"' | sort -u | split -l 3 - "$corpus/set/t_"
for t in urdf scene set sweep; do
  cargo +nightly fuzz run --fuzz-dir fuzz --sanitizer none "$t" "$corpus/$t" -- \
    -runs="$runs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
    2>&1 | tee "fuzz/$t.log" | grep -E "stat::number_of_executed_units|Done|crash|ERROR" || true
done
