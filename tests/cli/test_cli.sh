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
MC=$(cd "$(dirname "$0")" && pwd)/meshcheck.awk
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
# mc MODE [awk -v settings] FILES...: a measurement of written meshes (meshcheck.awk).
mc() { m=$1; shift; awk -v mode="$m" -f "$MC" "$@"; }
# below X B: X is a number and X < B; above X B: X is a number and X > B.
below() { awk -v a="$1" -v b="$2" 'BEGIN{exit !(a ~ /^[-+0-9.eE]+$/ && a + 0 < b + 0)}'; }
above() { awk -v a="$1" -v b="$2" 'BEGIN{exit !(a ~ /^[-+0-9.eE]+$/ && a + 0 > b + 0)}'; }
# check_hard REST FIXED HANDLE OUT AXIS DEG WHAT: hard constraints of a rotation: the fixed
# vertices exactly at rest, the handle at the rotation of its rest positions about its
# centroid (computed here; 1e-12 allows the two evaluation orders), free vertices moved.
check_hard() {
  d=$(mc diff "$1" "$4" "$2")
  [ "$d" = 0 ] && ok || bad "$7: fixed vertices moved by $d"
  d=$(mc rotation -v axis="$5" -v deg="$6" "$1" "$3" "$4")
  below "$d" 1e-12 && ok || bad "$7: handle $d from its targets"
  d=$(mc moved "$1" "$4" "$2" "$3")
  above "$d" 1e-3 && ok || bad "$7: free vertices moved only $d"
}

# ---- generate --------------------------------------------------------------------------
run_expect 0 "" "$E" generate bar --out bar.obj --fixed-out fixed.txt --handle-out handle.txt
grep -q "3762 vertices" out.txt && ok || bad "generate bar: $(cat out.txt)"
grep -q "(161 vertices)" out.txt && grep -q "(201)" out.txt && ok || bad "thesis selection counts"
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

# ---- real deformations: constraints, references, invariants -----------------------------
run_expect 0 "CHOLMOD" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --axis z --out twist.obj
check_hard bar.obj fixed.txt handle.txt twist.obj z 90 "twist"
run_expect 0 "frame 4/4" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --frames 4 --out-frames 'fr_%d.obj' --out twist4.obj
[ -f fr_1.obj ] && [ -f fr_4.obj ] && ok || bad "--out-frames files"
cmp -s fr_4.obj twist4.obj && ok || bad "last frame differs from --out"
vlines twist4.obj >c.txt; vlines twist.obj >b.txt; cmp -s b.txt c.txt && ok || bad "frame 4/4 differs from a one-step twist"
check_hard bar.obj fixed.txt handle.txt fr_2.obj z 45 "frame 2/4 (45 degrees)"
# --float: el_deform_float gives the double result to float precision (the bar is 8.9
# long: float spacing 1e-6; measured 5e-6 after the solve), with float-rounded targets.
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --float --out twistf.obj
d=$(mc diff twistf.obj twist.obj); below "$d" 2e-5 && ok || bad "--float: $d from the double result"
d=$(mc rotation -v axis=z -v deg=90 bar.obj handle.txt twistf.obj); below "$d" 1e-6 && ok || bad "--float: handle $d from its targets"
d=$(mc diff bar.obj twistf.obj fixed.txt); below "$d" 1e-6 && ok || bad "--float: fixed moved by $d"

# Six Laplacians (plane, rotate 10 about y): hard constraints; the two graph Laplacians
# against their own optimality condition (L L d)_i = 0 at free vertices, computed from the
# faces by meshcheck.awk; linearity in the targets; every Laplacian gives its own result.
for lap in constant umbrella fujiwara cotan-voronoi mean-value cotan; do
  run_expect 0 "" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate 10 --axis y --laplacian $lap --quiet --out "lap_$lap.obj"
  check_hard plane.obj pf.txt ph.txt "lap_$lap.obj" y 10 "--laplacian $lap"
  for t in 0.1,0,0.05 0.03,0,0.2 0.13,0,0.25; do
    "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --translate $t --laplacian $lap --quiet --out "t_$t.obj"
  done
  d=$(mc superpose plane.obj t_0.1,0,0.05.obj t_0.03,0,0.2.obj t_0.13,0,0.25.obj)
  below "$d" 1e-12 && ok || bad "--laplacian $lap: not linear in the targets ($d)"
done
for lap in constant umbrella; do
  d=$(mc stationary -v lap=$lap pf.txt ph.txt plane.obj "lap_$lap.obj")
  below "$d" 1e-9 && ok || bad "--laplacian $lap: (L L d) at free vertices $d (relative)"
done
d=$(mc stationary -v lap=umbrella pf.txt ph.txt plane.obj lap_constant.obj)
above "$d" 1e-4 && ok || bad "the stationarity check cannot tell umbrella from constant ($d)"
set -- constant umbrella fujiwara cotan-voronoi mean-value cotan
for a in "$@"; do for b in "$@"; do
  [ "$a" \< "$b" ] || continue
  d=$(mc diff "lap_$a.obj" "lap_$b.obj"); above "$d" 1e-5 && ok || bad "--laplacian $a and $b give the same result ($d)"
done; done

# Total curvature: hard constraints, not the bending result, and translation invariant
# (A 1 = 0): every vertex a handle, a translation moves every vertex by it.
run_expect 0 "UMFPACK" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate -30 --axis y --energy total-curvature --out p.obj
check_hard plane.obj pf.txt ph.txt p.obj y -30 "total curvature"
run_expect 0 "" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate -30 --axis y --out hard30.obj
d=$(mc diff p.obj hard30.obj); above "$d" 1e-3 && ok || bad "total curvature equals bending ($d)"
grep -hv '^#' pf.txt ph.txt >pall.txt
run_expect 0 "" "$E" deform --in plane.obj --handle pall.txt --translate 0.25,-0.5,0.125 --energy total-curvature --out tct.obj
d=$(mc translation -v tx=0.25 -v ty=-0.5 -v tz=0.125 plane.obj tct.obj)
below "$d" 1e-9 && ok || bad "total curvature: a translation of every constraint moves vertices by $d more"

# Soft constraints: not hard (the fixed vertices move a little), the constraint error falls
# like 1/lambda (100x lambda: measured 99.6x smaller), and the result tends to the hard one.
for s in 1e2 1e4; do
  run_expect 0 "" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --rotate -30 --axis y --constraint soft --soft-strength $s --out "ps_$s.obj"
done
e2=$(mc rotation -v axis=y -v deg=-30 plane.obj ph.txt ps_1e2.obj)
e4=$(mc rotation -v axis=y -v deg=-30 plane.obj ph.txt ps_1e4.obj)
above "$e4" 0 && ok || bad "soft: handle exactly at its targets"
above "$(mc diff plane.obj ps_1e4.obj pf.txt)" 0 && ok || bad "soft: fixed vertices exactly at rest"
awk -v a="$e2" -v b="$e4" 'BEGIN{exit !(b > 0 && a / b > 50 && a / b < 200)}' && ok || bad "soft: error $e2 at 1e2, $e4 at 1e4 (not ~1/lambda)"
h2=$(mc diff ps_1e2.obj hard30.obj); h4=$(mc diff ps_1e4.obj hard30.obj)
awk -v a="$h2" -v b="$h4" 'BEGIN{exit !(b < a / 50)}' && ok || bad "soft: distance to hard $h2 at 1e2, $h4 at 1e4"

# DEND and ARAP: hard constraints, not the linear result, and edge lengths kept better
# than by the linear solve (mean relative edge change; measured 0.0503 vs 0.0539 for
# DEND, 0.0096 vs 0.0112 for ARAP).
run_expect 0 "outer iterations" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 45 --axis x --detail dend --out dend.obj
check_hard bar.obj fixed.txt handle.txt dend.obj x 45 "DEND"
run_expect 0 "ARAP detail" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail arap --rotate 30 --out arap.obj
check_hard bar.obj fixed.txt handle.txt arap.obj z 30 "ARAP"
"$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 45 --axis x --quiet --out lin45.obj
"$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 30 --quiet --out lin30.obj
for c in "dend lin45" "arap lin30"; do
  set -- $c
  d=$(mc diff "$1.obj" "$2.obj"); above "$d" 1e-3 && ok || bad "$1 equals the linear result ($d)"
  ed=$(mc edges bar.obj "$1.obj"); el=$(mc edges bar.obj "$2.obj")
  below "$ed" "$el" && ok || bad "$1: mean edge change $ed, linear $el"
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
# Options are checked where they are parsed: out-of-range values are usage errors.
run_expect 2 "out of range (must be >= 0)" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --energy combined --stretch -1
run_expect 2 "--tolerance: 0 is out of range" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --solver iterative --tolerance 0
run_expect 2 "--soft-strength: 0 is out of range" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --soft-strength 0
run_expect 2 "--max-iterations" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --max-iterations 0
run_expect 2 "length 1e-150 to 1e+150" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 30 --axis 1e308,1e308,0
run_expect 2 "length 1e-150 to 1e+150" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 30 --axis 1e-200,0,0
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 90 --axis 0,0,1e100 --out twist_big_axis.obj
cmp -s twist.obj twist_big_axis.obj && ok || bad "axis (0,0,1e100) differs from z"
# Two disjoint triangles, only one constrained: an unconstrained component.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 4 5 6\n' >two.obj
printf '0 1 2\n' >two_f.txt
run_expect 1 "EL_ERR_UNCONSTRAINED_COMPONENT" "$E" deform --in two.obj --fixed two_f.txt
[ -f x.obj ] && bad "output written despite an error" || ok

# ---- measure: el_measure against the same quantities computed here ---------------------
awk 'BEGIN{for (i = 0; i < 3762; i++) print i}' >ball.txt
# every vertex a handle: a rotation is rigid, a scaling by 2 is not (rigidity error
# exactly 1 by its definition), volume x 8, every edge twice as long.
run_expect 0 "" "$E" deform --in bar.obj --handle ball.txt --rotate 37 --axis 1,2,3 --out rigid.obj
run_expect 0 "" "$E" deform --in bar.obj --handle ball.txt --handle-matrix '2 0 0 0  0 2 0 0  0 0 2 0  0 0 0 1' --out scaled.obj
measured() { awk -F': ' -v k="$1" '$1 == k {print $2}' out.txt; }
run_expect 0 "" "$E" measure bar.obj bar.obj
below "$(measured 'rigidity error')" 1e-20 && [ "$(measured 'volume ratio')" = 1 ] \
  && [ "$(measured 'mean relative edge-length change')" = 0 ] && ok || bad "measure of the rest: $(cat out.txt)"
run_expect 0 "" "$E" measure bar.obj rigid.obj
below "$(measured 'rigidity error')" 1e-20 && ok || bad "rigid motion: rigidity error $(measured 'rigidity error')"
v=$(measured 'volume ratio'); awk -v v="$v" 'BEGIN{exit !(v - 1 < 1e-12 && 1 - v < 1e-12)}' && ok || bad "rigid motion: volume ratio $v"
below "$(measured 'mean relative edge-length change')" 1e-12 && ok || bad "rigid motion: edge change $(cat out.txt)"
run_expect 0 "" "$E" measure bar.obj scaled.obj
[ "$(measured 'rigidity error')" = 1 ] && [ "$(measured 'volume ratio')" = 8 ] \
  && [ "$(measured 'mean relative edge-length change')" = 1 ] && ok || bad "scaling by 2: $(cat out.txt)"
# The twist: the volume ratio and the edge change equal meshcheck.awk's (1e-12 relative).
run_expect 0 "" "$E" measure bar.obj twist.obj
for q in "volume ratio:volume" "mean relative edge-length change:edges"; do
  a=$(measured "${q%:*}"); b=$(mc "${q#*:}" bar.obj twist.obj)
  awk -v a="$a" -v b="$b" 'BEGIN{d = a - b; if (d < 0) d = -d; exit !(b > 0 && d < 1e-12 * b)}' \
    && ok || bad "twist: ${q%:*} $a, computed here $b"
done
above "$(measured 'rigidity error')" 1e-4 && ok || bad "twist: rigidity error $(measured 'rigidity error')"
# ARAP is more rigid than the linear solve; SR-ARAP trades some of that rigidity for
# smooth rotations (measured 0.0019 against linear 0.0015 and ARAP below both), and
# is ARAP without smoothing.
run_expect 0 "" "$E" measure bar.obj lin30.obj
rl=$(measured 'rigidity error')
run_expect 0 "" "$E" measure bar.obj arap.obj
ra=$(measured 'rigidity error')
below "$ra" "$rl" && ok || bad "ARAP rigidity error $ra, linear $rl"
run_expect 0 "SR-ARAP detail" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail sr-arap --rotation-smoothing 0.05 --rotate 30 --out srarap.obj
check_hard bar.obj fixed.txt handle.txt srarap.obj z 30 "SR-ARAP"
d=$(mc diff srarap.obj arap.obj); above "$d" 1e-6 && ok || bad "SR-ARAP equals ARAP ($d)"
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail sr-arap --rotation-smoothing 0 --rotate 30 --out srarap0.obj
d=$(mc diff srarap0.obj arap.obj); below "$d" 1e-9 && ok || bad "SR-ARAP with smoothing 0 differs from ARAP by $d"
run_expect 2 "--rotation-smoothing: -1 is out of range" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail sr-arap --rotation-smoothing -1
# The linear cold start: the constraints hold, the result is ARAP's from another start (it
# differs from the identity start's, and still beats the linear energy); a bad name is a
# usage error.
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail arap --detail-start linear --rotate 30 --out arapl.obj
check_hard bar.obj fixed.txt handle.txt arapl.obj z 30 "ARAP, linear start"
d=$(mc diff arapl.obj arap.obj); above "$d" 1e-9 && ok || bad "the linear start changed nothing ($d)"
run_expect 0 "" "$E" measure bar.obj arapl.obj
below "$(measured 'rigidity error')" "$rl" && ok || bad "ARAP (linear start) rigidity error above linear"
run_expect 2 "--detail-start" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail arap --detail-start sideways
# Preserve Volume: the constraints hold and the written bar encloses the rest volume (to the
# file's 9 digits), where ARAP without it changes the volume; with detail none, and on an
# open mesh, it is an error.
run_expect 0 "restored" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail arap --preserve-volume --rotate 90 --axis x --out arapv.obj
check_hard bar.obj fixed.txt handle.txt arapv.obj x 90 "ARAP, preserve volume"
run_expect 0 "" "$E" measure bar.obj arapv.obj
v=$(measured 'volume ratio')
awk -v v="$v" 'BEGIN{d = v - 1; if (d < 0) d = -d; exit !(d < 1e-7)}' && ok || bad "preserve volume: volume ratio $v"
run_expect 0 "" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --detail arap --rotate 90 --axis x --quiet --out arap90.obj
run_expect 0 "" "$E" measure bar.obj arap90.obj
v=$(measured 'volume ratio')
awk -v v="$v" 'BEGIN{d = v - 1; if (d < 0) d = -d; exit !(d > 1e-3)}' && ok || bad "ARAP alone: volume ratio $v, too close to 1 to test"
run_expect 1 "closed mesh" "$E" deform --in plane.obj --fixed pf.txt --handle ph.txt --detail arap --preserve-volume --rotate 30 --out x.obj
run_expect 1 "detail mode" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --preserve-volume --out x.obj
# An open mesh has no volume; two different meshes are a usage error; files are checked.
run_expect 0 "" "$E" measure plane.obj p.obj
grep -q "^volume ratio: none (the mesh is not closed)$" out.txt && ok || bad "open mesh: $(cat out.txt)"
run_expect 2 "are not the same mesh" "$E" measure bar.obj plane.obj
run_expect 2 "needs two meshes" "$E" measure bar.obj
run_expect 3 "nope.obj" "$E" measure bar.obj nope.obj

# ---- hostile input (issue 9): sizes checked, strict parsing, atomic writes ---------------
# A memory limit where it can be set (not under AddressSanitizer, which reserves more).
if (ulimit -v 1048576 && "$E" --version) >/dev/null 2>&1; then LIMIT_V=1048576; else LIMIT_V=unlimited; fi
printf 'OFF\n700000000 100 0\n' >huge.off
[ "$(wc -c <huge.off)" -eq 20 ] && ok || bad "huge.off is not 20 bytes"
run_expect 3 "file too short" sh -c "ulimit -v $LIMIT_V; exec \"\$0\" info --in huge.off" "$E"
if [ "$LIMIT_V" != unlimited ]; then
  run_expect 4 "out of memory" sh -c "ulimit -v $LIMIT_V; exec \"\$0\" generate bar --verts 200000000 --out huge.obj" "$E"
fi
# One face of 100,000 corners (a circle): above the ear clipping limit it is fanned (linear
# time), and the report says so. The time is printed, not asserted (timings are noisy).
awk 'BEGIN{n=100000; for(i=0;i<n;i++){a=6.283185307179586*i/n; printf "v %.9f %.9f 0\n", cos(a), sin(a)}
  printf "f"; for(i=1;i<=n;i++) printf " %d", i; printf "\n"}' >bigface.obj
t0=$(date +%s%N)
run_expect 0 "" "$E" info --in bigface.obj
t1=$(date +%s%N)
grep -q "^triangles: 99998$" out.txt && grep -q "fan-triangulated faces: 1 (more than 4096 corners" out.txt \
  && ok || bad "100,000-corner face: $(cat out.txt)"
ms=$(( (t1 - t0) / 1000000 ))
echo "100,000-corner face read in $ms ms"
# Empty, garbage and binary files, trailing data: file errors naming line (and byte).
: >empty.obj
run_expect 3 "empty.obj: no vertices and no faces (the file is empty)" "$E" info --in empty.obj
printf 'hello\nworld\n' >words.obj
run_expect 3 "words.obj: no vertices and no faces (not an OBJ file" "$E" info --in words.obj
printf 'v 0 0 0\nv 1 0 0\n\001\002\377\000junk\n' >binary.obj
run_expect 3 "binary.obj:3: binary data (byte 0x01 at offset 16)" "$E" info --in binary.obj
printf 'OFF\n3 1 0 junk\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >cnt.off
run_expect 3 'cnt.off:2: unexpected text "junk" after the counts' "$E" info --in cnt.off
printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n' >tail.off
run_expect 3 "tail.off:7: trailing data" "$E" info --in tail.off
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n9 9 9\n' >tail.ply
run_expect 3 "tail.ply:14: trailing data" "$E" info --in tail.ply
printf 'ply\nformat ascii 1.0\nelement vertex 700000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n' >huge.ply
run_expect 3 "file too short" "$E" info --in huge.ply
printf '0 1\n2\0003\n' >nul.txt
run_expect 3 "nul.txt:2: binary data (byte 0x00 at offset 5)" "$E" deform --in bar.obj --fixed nul.txt --handle handle.txt
printf '0 1\n2 0.5\0003\n' >nulw.txt
run_expect 3 "nulw.txt:2: binary data" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --weights nulw.txt --constraint soft
printf '1 0 0 0  0 1 0 0  0 0 1 0\n0 0 0\0001\n' >mnul.txt
run_expect 3 "mnul.txt:2: binary data (byte 0x00" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --handle-matrix-file mnul.txt
mkdir -p adir.obj
run_expect 3 "adir.obj: cannot read: it is a directory" "$E" info --in adir.obj
run_expect 3 "adir.obj: cannot read: it is a directory" "$E" deform --in bar.obj --fixed adir.obj
run_expect 3 "adir.obj: cannot write: it is a directory" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --out adir.obj
# A write that fails (file size limit: 64 blocks, the bar's OBJ is ~400 KB) keeps the old
# file, says why, and leaves no temporary file.
cp quads.obj keep.obj
run_expect 3 "keep.obj: write failed: File too large; the old file (if any) is kept" \
  sh -c 'ulimit -f 64; exec "$0" deform --in bar.obj --fixed fixed.txt --handle handle.txt --rotate 10 --out keep.obj' "$E"
cmp -s quads.obj keep.obj && ok || bad "a failed write changed the old file"
[ -z "$(ls -a | grep '\.keep\.obj\.tmp-')" ] && ok || bad "temporary file left: $(ls -a | grep tmp-)"
run_expect 3 "write failed" sh -c 'ulimit -f 64; exec "$0" generate bar --out keep.obj' "$E"
cmp -s quads.obj keep.obj && ok || bad "a failed generate changed the old file"
# A successful write replaces the file and gives it the usual mode.
run_expect 0 "" sh -c 'umask 022; exec "$0" deform --in quads.obj --fixed qf.txt --handle qh.txt --energy membrane --out keep.obj' "$E"
[ "$(stat -c %a keep.obj)" = 644 ] && ok || bad "written file mode $(stat -c %a keep.obj)"
run_expect 2 "combined needs --stretch + --bend > 0" "$E" deform --in bar.obj --fixed fixed.txt --handle handle.txt --energy combined --stretch 0 --bend 0

run_expect 0 "" "$E" --help
grep -q -- "--handle-matrix" out.txt && grep -q -- "--detail-strength" out.txt && ok || bad "--help incomplete"
grep -q "^  0 success" out.txt && grep -q "^  2 usage error" out.txt && grep -q "^  3 file error" out.txt \
  && grep -q "^  1 engine error" out.txt && grep -q "^  4 out of memory" out.txt && ok || bad "--help lacks the exit codes"

echo "test_cli.sh: $checks checks, $fails failures"
[ "$fails" -eq 0 ]
