#!/bin/sh
# test_cli.sh - end-to-end tests of the `elastica` command (CTest: cli.commands).
#   usage: sh test_cli.sh PATH/TO/elastica WORKDIR
# Asserts: identity deforms reproduce the input exactly; a --handle-matrix translation
# with handle-only constraints moves every vertex by the translation (the bending energy
# is translation invariant) and the handle exactly; faces survive; OFF/PLY paths; frames;
# demo output; and that bad input gives a non-zero exit status with a useful message.

# shellcheck disable=SC2015  # "check && ok || bad": ok always succeeds
E=${1:?usage: test_cli.sh ELASTICA WORKDIR}
W=${2:?usage: test_cli.sh ELASTICA WORKDIR}
case $E in /*) ;; *) E=$(cd "$(dirname "$E")" && pwd)/$(basename "$E") ;; esac
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 2

fails=0
checks=0
ok()   { checks=$((checks + 1)); }
bad()  { checks=$((checks + 1)); fails=$((fails + 1)); echo "FAIL: $*" >&2; }

# run_expect CODE GREP-PATTERN -- command...   (stderr must contain the pattern)
run_expect() {
  want=$1; pat=$2; shift 2
  "$@" >out.txt 2>err.txt
  rc=$?
  if [ "$rc" -ne "$want" ]; then
    bad "exit $rc (expected $want): $*"; sed 's/^/    /' err.txt >&2; return
  fi
  if [ -n "$pat" ] && ! grep -q -- "$pat" err.txt; then
    bad "message lacks '$pat': $*"; sed 's/^/    /' err.txt >&2; return
  fi
  ok
}

vlines() { grep '^v ' "$1" | awk '{print $2, $3, $4}'; }

# ---- generate --------------------------------------------------------------------------
run_expect 0 "" "$E" generate bar --out bar.obj --fixed-out fixed.txt --handle-out handle.txt
grep -q "3762 vertices" out.txt && ok || bad "generate bar: $(cat out.txt)"
grep -q "(161 vertices)" out.txt && grep -q "(201)" out.txt && ok || bad "seed selection counts"
[ "$(grep -c '^v ' bar.obj)" -eq 3762 ] && ok || bad "bar.obj vertex lines"
[ "$(grep -c '^f ' bar.obj)" -eq 7520 ] && ok || bad "bar.obj face lines"
[ "$(grep -vc '^#' fixed.txt)" -eq 161 ] && ok || bad "fixed.txt count"
[ "$(grep -vc '^#' handle.txt)" -eq 201 ] && ok || bad "handle.txt count"
run_expect 0 "" "$E" generate plane --out plane.obj --fixed-out pf.txt --handle-out ph.txt
grep -q "2115 vertices" out.txt && grep -q "(90 vertices)" out.txt && grep -q "(180)" out.txt \
  && ok || bad "generate plane: $(cat out.txt)"
run_expect 0 "" "$E" generate bar --verts 10000 --out bar10k.off
grep -q "9602 vertices" out.txt && ok || bad "bar --verts 10000: $(cat out.txt)"

# ---- info: slab counts on the generated bar --------------------------------------------
run_expect 0 "" "$E" info --in bar.obj --fixed-slab 'z<0.15' --handle-slab 'z > 8.65'
grep -q "^fixed: 161$" out.txt && grep -q "^handle: 201$" out.txt && grep -q "^free: 3400$" out.txt \
  && ok || bad "info slab counts: $(cat out.txt)"
run_expect 0 "" "$E" info --in bar.obj --fixed-slab 'x<-0.45' --handle-slab 'x>=0.5&z>=8.9'
grep -q "^fixed: 990$" out.txt && grep -q "^handle: 11$" out.txt && ok || bad "info box: $(cat out.txt)"
# Repeated slab options are a union.
run_expect 0 "" "$E" info --in bar.obj --fixed-slab 'z<0.05' --fixed-slab 'z>8.85'
grep -q "^fixed: 242$" out.txt && ok || bad "slab union: $(cat out.txt)"

# ---- identity deform reproduces the input exactly --------------------------------------
run_expect 0 "bind info" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --out id.obj
vlines bar.obj >a.txt; vlines id.obj >b.txt
cmp -s a.txt b.txt && ok || bad "identity deform changed positions"
grep '^f ' bar.obj >fa.txt; grep '^f ' id.obj >fb.txt
cmp -s fa.txt fb.txt && ok || bad "identity deform changed faces"
I='1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1'
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --handle-matrix "$I" --out id2.obj
vlines id2.obj >b.txt; cmp -s a.txt b.txt && ok || bad "identity matrix changed positions"
for en in membrane combined total-curvature; do
  run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --energy $en --out id3.obj
  vlines id3.obj >b.txt; cmp -s a.txt b.txt && ok || bad "identity deform ($en) changed positions"
done
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --solver iterative --out id4.obj
vlines id4.obj >b.txt; cmp -s a.txt b.txt && ok || bad "identity deform (iterative) changed positions"

# ---- --handle-matrix translation, handle-only constraints: every vertex moves by t ------
T='1 0 0 0.25  0 1 0 -0.5  0 0 1 0.125  0 0 0 1'
for sel in "--handle handle.txt" "--handle handle.txt --handle fixed.txt"; do
  # shellcheck disable=SC2086
  run_expect 0 "" "$E" deform --in bar.obj $sel --handle-matrix "$T" --out tr.obj
  vlines tr.obj >b.txt
  # max | (out - in) - t | over all vertices and coordinates
  dev=$(paste -d' ' a.txt b.txt | awk 'BEGIN{m=0}
    { d1=$4-$1-0.25; d2=$5-$2+0.5; d3=$6-$3-0.125;
      if(d1<0)d1=-d1; if(d2<0)d2=-d2; if(d3<0)d3=-d3;
      if(d1>m)m=d1; if(d2>m)m=d2; if(d3>m)m=d3 } END{printf "%.3g", m}')
  # The reduced bending system of this 89-segment bar has a condition number near 1e8:
  # 7e-10 is measured; 1e-7 (1e-8 of the bar's length) leaves room for other BLAS.
  awk -v d="$dev" 'BEGIN{exit !(d < 1e-7)}' && ok || bad "translation ($sel): max deviation $dev"
done
# Handle vertices are exactly x + t (the documented evaluation order).
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --handle-matrix "$T" --out tr2.obj
vlines tr2.obj >b.txt
nexact=$(grep -v '^#' handle.txt | awk 'NR==FNR{h[$1+1]=1; next} (FNR in h)' - b.txt >hb.txt; \
         grep -v '^#' handle.txt | awk 'NR==FNR{h[$1+1]=1; next} (FNR in h)' - a.txt >ha.txt; \
         paste -d' ' ha.txt hb.txt | awk '($4==$1+0.25 && $5==$2+(-0.5) && $6==$3+0.125){n++} END{print n+0}')
[ "$nexact" -eq 201 ] && ok || bad "handle vertices exactly translated: $nexact of 201"
# Fixed vertices stay exactly at rest.
grep -v '^#' fixed.txt | awk 'NR==FNR{h[$1+1]=1; next} (FNR in h)' - a.txt >fa2.txt
grep -v '^#' fixed.txt | awk 'NR==FNR{h[$1+1]=1; next} (FNR in h)' - b.txt >fb2.txt
cmp -s fa2.txt fb2.txt && ok || bad "fixed vertices moved"
# The Blender regression test's spelling (--fixed-indices/--handle-indices, %.9g matrix).
run_expect 0 "" "$E" deform --in bar.obj --out tr4.obj --fixed-indices fixed.txt --handle-indices handle.txt --handle-matrix "$T"
cmp -s tr2.obj tr4.obj && ok || bad "--fixed-indices/--handle-indices differ from --fixed/--handle"
# Same matrix from a file gives the same result.
printf '# translation\n%s\n' "$T" >m.txt
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --handle-matrix-file m.txt --out tr3.obj
cmp -s tr2.obj tr3.obj && ok || bad "--handle-matrix-file differs from --handle-matrix"

# ---- a real deformation: the twist keeps fixed vertices, moves handles by the rotation --
run_expect 0 "CHOLMOD" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --axis z --out twist.obj
grep -q "max |X'-C| at constraints 0," err.txt && ok || bad "twist: constraints not exact: $(grep 'deform:' err.txt)"
vlines twist.obj >b.txt; cmp -s a.txt b.txt && bad "twist did not move anything" || ok
run_expect 0 "frame 4/4" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --frames 4 --out-frames 'fr_%d.obj' --out twist4.obj
[ -f fr_1.obj ] && [ -f fr_4.obj ] && ok || bad "--out-frames files"
cmp -s fr_4.obj twist4.obj && ok || bad "last frame differs from --out"
vlines twist4.obj >c.txt; vlines twist.obj >b.txt; cmp -s b.txt c.txt && ok || bad "frame 4/4 differs from a one-step twist"
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --float --out twistf.obj
run_expect 0 "outer iterations" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 45 --axis x --detail dend --out dend.obj
run_expect 0 "UMFPACK" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate -30 --axis y --energy total-curvature --out p.obj
run_expect 0 "" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate -30 --axis y --constraint soft --soft-strength 1e4 --out ps.obj
for lap in constant umbrella fujiwara cotan-voronoi mean-value cotan; do
  run_expect 0 "" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate 10 --axis y --laplacian $lap --quiet
done

# ---- other formats and polygons --------------------------------------------------------
run_expect 0 "" "$E" deform --in bar10k.off --fixed-slab 'z<0.15' --handle-slab 'z>8.65' --out id10k.ply
awk 'f{print $1, $2, $3} /^end_header/{f=1}' id10k.ply | head -9602 >b.txt
awk 'NR>3 && NR<=3+9602 {print $1, $2, $3}' bar10k.off >a10.txt
cmp -s a10.txt b.txt && ok || bad "OFF -> PLY identity changed positions"
cat >quads.obj <<'EOF'
# a 3 x 1 strip of quads and one pentagon, with vt
v 0 0 0
v 1 0 0
v 2 0 0
v 3 0 0
v 0 1 0
v 1 1 0
v 2 1 0
v 3 1 0
v 4.5 0.5 0
v 4 0 0
v 4 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 6/3 5/4
f 2 3 7 6
f 3 4 8 7
f -8 -2 -3 -1 -4
EOF
run_expect 0 "" "$E" info --in quads.obj
grep -q "triangles: 9" out.txt && grep -q "quads 3, larger 1" out.txt && ok || bad "quads info: $(cat out.txt)"
printf '0 4\n' >qf.txt; printf '8\n' >qh.txt
run_expect 0 "" "$E" deform --in quads.obj --fixed qf.txt --handle qh.txt --energy membrane --handle-matrix "$I" --out quads_out.obj
grep '^f ' quads_out.obj >fb.txt
printf 'f 1/1 2/2 6/3 5/4\nf 2 3 7 6\nf 3 4 8 7\nf 4 10 9 11 8\n' >fa.txt
cmp -s fa.txt fb.txt && ok || bad "polygons not kept: $(cat fb.txt)"
grep -q '^vt 1 1$' quads_out.obj && ok || bad "vt not kept"

# ---- demo ---------------------------------------------------------------------------------
run_expect 0 "" "$E" demo --out demo --quiet
for f in bar_rest.obj bar_fixed.txt bar_handle.txt bar_twist90_bending.obj \
         bar_twist90_total-curvature.obj bar_bend90_bending.obj bar_bend90_bending_dend.obj \
         plane_rest.obj plane_rot30_bending.obj commands.sh; do
  [ -s "demo/$f" ] && ok || bad "demo/$f missing"
done
grep -q "| bar | twist90" out.txt && ok || bad "demo table"

# ---- errors: non-zero exit and a message ---------------------------------------------------
run_expect 3 "nope.obj" "$E" deform --in nope.obj --fixed fixed.txt
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n' >badidx.obj
run_expect 3 "badidx.obj:4:" "$E" deform --in badidx.obj --fixed-slab 'x<1'
printf 'v 0 0 0\nv 1 0\n' >badv.obj
run_expect 3 "badv.obj:2:" "$E" info --in badv.obj
printf '0 1\n99999\n' >badsel.txt
run_expect 3 "badsel.txt:2:" "$E" deform --in bar.obj --fixed badsel.txt --handle handle.txt
run_expect 3 "missing.txt" "$E" deform --in bar.obj --fixed missing.txt
run_expect 2 "unknown option" "$E" deform --in bar.obj --bogus
run_expect 2 "needs a value" "$E" deform --in bar.obj --fixed
run_expect 2 "required" "$E" deform --fixed fixed.txt
run_expect 2 "axis" "$E" deform --in bar.obj --fixed-slab 'w<1'
run_expect 2 "16" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --handle-matrix '1 0 0 0 0 1 0 0 0 0 1 0 0 0 0'
run_expect 2 "cannot be combined" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --handle-matrix "$I" --rotate 5
run_expect 2 "expected constant" "$E" deform --in bar.obj --fixed fixed.txt --laplacian cot
run_expect 2 "both fixed and handle" "$E" deform --in bar.obj --fixed fixed.txt --handle fixed.txt
run_expect 2 "unknown format" "$E" deform --in bar.obj --fixed fixed.txt --out x.stl
run_expect 2 "unknown command" "$E" frobnicate
run_expect 2 "exactly one %d" "$E" deform --in bar.obj --fixed fixed.txt --out-frames 'f_%s.obj'
run_expect 1 "EL_ERR_NO_CONSTRAINT" "$E" deform --in bar.obj --out x.obj
run_expect 0 "ARAP detail" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail arap --rotate 30 --out arap.obj
run_expect 1 "EL_ERR_INVALID_ARGUMENT" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --energy combined --stretch -1
# Two disjoint triangles, only one constrained: an unconstrained component.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 4 5 6\n' >two.obj
printf '0 1 2\n' >two_f.txt
run_expect 1 "EL_ERR_UNCONSTRAINED_COMPONENT" "$E" deform --in two.obj --fixed two_f.txt
[ -f x.obj ] && bad "output written despite an error" || ok

run_expect 0 "" "$E" --help
grep -q -- "--handle-matrix" out.txt && grep -q -- "--detail-strength" out.txt && ok || bad "--help incomplete"

echo "test_cli.sh: $checks checks, $fails failures"
[ "$fails" -eq 0 ]
