#!/usr/bin/env bash
# Redraws docs/images/volume_sections.svg: the middle cross-section of the 100k-vertex bar
# (`elastica generate bar --verts 100000`, 101714 vertices), its lowest tenth fixed and its
# highest tenth turned 90 degrees about x (bench/detail/detail_bench.c's region and motion),
# after 300 ARAP iterations without and with Preserve Volume (demo/volume_sections.py).
# About 15 s here.
#   scripts/volume-sections.sh [OUT.svg] [ITERATIONS]   (default docs/images/volume_sections.svg, 300)
set -euo pipefail
. "$(dirname "$0")/common.sh"
svg="${1:-$ELASTICA_ROOT/docs/images/volume_sections.svg}"
its="${2:-300}"
work="$ELASTICA_ROOT/out/volume-sections"
[ -f "$ELASTICA_ROOT/build/CMakeCache.txt" ] || "$ELASTICA_ROOT/scripts/build-engine.sh"
cmake --build "$ELASTICA_ROOT/build" -j2 --target elastica_cli elastica_detail_bench >/dev/null
rm -rf "$work"
mkdir -p "$work/arap" "$work/volume" "$(dirname "$svg")"
"$ELASTICA_ROOT/build/elastica" generate bar --verts 100000 --out "$work/bar.off" 2>/dev/null
bench="$ELASTICA_ROOT/build/elastica_detail_bench"
"$bench" "$work/bar.off" --modes arap --iterations "$its" --write-positions "$work/arap" | tail -1
"$bench" "$work/bar.off" --modes arap --iterations "$its" --preserve-volume 1 \
  --write-positions "$work/volume" | tail -1
python3 "$ELASTICA_ROOT/demo/volume_sections.py" "$work/bar.off" "$svg" \
  "ARAP=$work/arap/arap.pos" "ARAP + Preserve Volume=$work/volume/arap.pos" \
  --title "The bar's middle section after $its ARAP iterations (90 degree bend)"
log "wrote $svg"
