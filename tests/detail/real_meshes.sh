#!/bin/sh
# The detail modes on real meshes from Debian's libcgal-demo package (the closed armadillo,
# 26,002 vertices, bunny00, 37,706, and cheese, 8,629, genus 133 with many needle triangles,
# where ARAP's weights must clamp each cotangent as CGAL's do) and on the thesis's bar, with
# the region and motion of bench/detail/detail_bench.c: the lowest tenth along z fixed, the
# highest tenth turned 90 degrees about the x axis through its centroid, 10 detail iterations.
#
# Checks, per mesh:
#   - ARAP's rigidity error is at most 1.05 x CGAL 5.5's Surface_mesh_deformation (ARAP, the
#     same region, motion and iteration count); CGAL's figures are recorded below, measured by
#       bench/detail/compare.sh 10 armadillo bunny00 cheese
#     (and for the bar, elastica generate bar --out bar.off, then the same two programs on it),
#     so this test needs no CGAL;
#   - DEND's rigidity error is at most 0.5 x linear bending's (the same run);
#   - on the armadillo (a motion that keeps the volume) ARAP's and DEND's volume within 2 %.
# The bunny's top tenth turned about x folds its ears into its back: every method, CGAL's
# included, loses about a third of the volume there, so no volume check.
#
#   real_meshes.sh DETAIL_BENCH ELASTICA WORKDIR
set -eu
bench=$1
cli=$2
work=$3
data=/usr/share/doc/libcgal-dev/data.tar.gz
mkdir -p "$work"
if [ ! -f "$data" ]; then
  echo "real_meshes: $data is missing: install Debian's libcgal-demo (scripts/install-deps.sh)" >&2
  exit 1
fi
for m in armadillo bunny00 cheese; do
  [ -s "$work/$m.off" ] || tar -xzf "$data" -O "data/meshes/$m.off" > "$work/$m.off"
done
"$cli" generate bar --out "$work/bar.off" > /dev/null

# CGAL 5.5 ARAP rigidity error after 10 iterations (el_measure of CGAL's result)
cgal_bar=1.170643e-02
cgal_armadillo=5.587144e-04
cgal_bunny00=3.867501e-02
cgal_cheese=2.572766e-02

limit() { awk -v c="$1" 'BEGIN { printf "%.6e", 1.05 * c }'; }
fail=0
"$bench" "$work/bar.off" --iterations 10 --modes bending,dend,arap \
  --expect arap "$(limit $cgal_bar)" --expect-ratio dend bending 0.5 || fail=1
"$bench" "$work/armadillo.off" --iterations 10 --modes bending,dend,arap \
  --expect arap "$(limit $cgal_armadillo)" --expect-ratio dend bending 0.5 \
  --expect-volume arap 0.02 --expect-volume dend 0.02 || fail=1
"$bench" "$work/bunny00.off" --iterations 10 --modes bending,dend,arap \
  --expect arap "$(limit $cgal_bunny00)" --expect-ratio dend bending 0.5 || fail=1
"$bench" "$work/cheese.off" --iterations 10 --modes bending,dend,arap \
  --expect arap "$(limit $cgal_cheese)" --expect-ratio dend bending 0.5 || fail=1
if [ $fail -ne 0 ]; then
  echo "real_meshes: FAILED" >&2
  exit 1
fi
echo "real_meshes: all checks passed"
