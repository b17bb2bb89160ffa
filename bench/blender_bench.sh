#!/usr/bin/env bash
# Discrete Elastica vs Blender's Laplacian Deform in the same patched Blender binary (see
# bench/blender_bench.py). Builds what is missing, then writes out/bench/blender_bench.md.
# Extra arguments go to the script, e.g. --sizes 3762,9602 --frames 8.
set -euo pipefail
. "$(dirname "$0")/../scripts/common.sh"
[ -x "$ELASTICA_ROOT/build/elastica" ] || "$ELASTICA_ROOT/scripts/build-engine.sh"
[ -x "$BLENDER_BIN" ] || "$ELASTICA_ROOT/scripts/build-blender.sh"
mkdir -p "$ELASTICA_ROOT/out/bench"
ELASTICA_CLI="$ELASTICA_ROOT/build/elastica" "$BLENDER_BIN" --background --factory-startup \
  --python-exit-code 1 --python "$ELASTICA_ROOT/bench/blender_bench.py" -- \
  --out "$ELASTICA_ROOT/out/bench/blender_bench.md" "$@"
