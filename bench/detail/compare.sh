#!/usr/bin/env bash
# Compares the detail modes with CGAL 5.5's ARAP and SR-ARAP on real meshes from Debian's
# libcgal-demo package (its data.tar.gz) and on the thesis's bar, with the region and motion of
# bench/detail/detail_bench.c (lowest tenth along z fixed, highest tenth turned 90 degrees about
# the x axis through its centroid), ITER iterations each. One run; prints one table per mesh.
#   bench/detail/compare.sh [ITER] [MESH...]      (default 10; armadillo bunny00 refined_elephant)
set -euo pipefail
. "$(dirname "$0")/../../scripts/common.sh"
iter=${1:-10}
shift || true
meshes=("$@")
[ ${#meshes[@]} -gt 0 ] || meshes=(armadillo bunny00 refined_elephant)
missing=()
for p in libcgal-dev libcgal-demo libeigen3-dev g++; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
build="$ELASTICA_ROOT/build-bench-cgal"
cmake -S "$ELASTICA_ROOT" -B "$build" -DCMAKE_BUILD_TYPE=Release -DELASTICA_BENCH_CGAL=ON >/dev/null
cmake --build "$build" -j"$(nproc)" --target elastica_detail_bench elastica_cgal_arap >/dev/null
work="$ELASTICA_ROOT/out/bench-detail"
mkdir -p "$work"
for m in "${meshes[@]}"; do
  mesh="$work/$m.off"
  [ -f "$mesh" ] || tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -O "data/meshes/$m.off" > "$mesh"
  "$build/elastica_detail_bench" "$mesh" --iterations "$iter" --write-roles "$work/$m.roles"
  for mode in arap srarap; do
    "$build/elastica_cgal_arap" "$mesh" "$work/$m.roles" "$mode" "$iter" "$work/$m.cgal-$mode.off" \
      | sed "s/^cgal/cgal-$mode/"
    "$build/elastica_detail_bench" "$mesh" --measure "$work/$m.cgal-$mode.off" | tail -1
  done
done
