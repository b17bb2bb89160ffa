#!/usr/bin/env bash
# The render-farm test: starts a one-node Slurm cluster on this machine (tests/farm/cluster.sh,
# the test's own munged, slurmctld and slurmd, stopped by pid on exit), writes the demo scene
# with a 12-frame animation, renders it once in one local Blender process (the reference), then
# through scripts/farm-render.sh as 3 array tasks of 4 frames with 1 thread per task and again
# with 2, and checks:
#   - every farm frame equals the reference frame bitwise (pixels);
#   - the evaluated positions of every frame are bitwise equal in the reference and both runs;
#   - the logs show 3 tasks with the thread counts asked for, every farm frame on the fast path
#     (from the basis saved in the file) and no factorization on the fast path;
#   - a job whose task fails makes the dependent check job go away and --wait fail.
# Artifacts in out/tests/farm/ (contact_sheet.png: the sheet the check job wrote).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
. "$here/../../scripts/common.sh"
. "$here/cluster.sh"
BL="${ELASTICA_BLENDER:-$BLENDER_BIN}"
art="${ELASTICA_ARTIFACTS:-$ELASTICA_ROOT/out/tests}/farm"
frames=1-12
rm -rf "$art"
mkdir -p "$art"
# Slurm's state and munge's socket: a short path (socket paths are limited to 108 bytes).
cluster="$(mktemp -d -t elastica-farm.XXXXXX)"
cleanup() {
  farm_cluster_stop
  cp -r "$cluster/log" "$art/slurm-logs" 2>/dev/null || true
  rm -rf "$cluster"
}
trap cleanup EXIT
unset DISPLAY
SECONDS=0
step() { farm_log "[$SECONDS s] $*"; }

bl() { # log-name, blender arguments (background, under Xvfb)
  local name="$1"
  shift
  if ! xvfb-run -a -s "-screen 0 1280x720x24" "$BL" --background --factory-startup \
    --python-exit-code 1 "$@" >"$art/$name.log" 2>&1; then
    tail -30 "$art/$name.log" >&2
    farm_log "FAIL: $name (log $art/$name.log)"
    exit 1
  fi
}

step "farm-render.sh refuses bad arguments before submitting"
: >"$art/args.blend"
bad_args() { # expected words in the message, then the arguments
  local want="$1"
  shift
  if "$ELASTICA_ROOT/scripts/farm-render.sh" "$@" 2>"$art/bad.err"; then
    farm_log "FAIL: farm-render.sh accepted: $*"
    exit 1
  fi
  grep -q "$want" "$art/bad.err" || {
    farm_log "FAIL: farm-render.sh $*: expected '$want', said: $(cat "$art/bad.err")"
    exit 1
  }
}
bad_args "cannot read" "$art/missing.blend" --frames 1-4 --chunk 2
bad_args "first frame is after the last" "$art/args.blend" --frames 5-1 --chunk 2
bad_args "wants A-B" "$art/args.blend" --frames 1:4 --chunk 2
bad_args "positive number of frames" "$art/args.blend" --frames 1-4 --chunk 0
bad_args "positive number" "$art/args.blend" --frames 1-4 --chunk 2 --threads x
bad_args "no Blender at" "$art/args.blend" --frames 1-4 --chunk 2 --blender "$art/missing"
bad_args "unknown option" "$art/args.blend" --frames 1-4 --chunk 2 --frame 3

step "starting Slurm"
farm_cluster_start "$cluster"

step "writing the scene"
bl make_scene --python "$here/make_scene.py" -- "$art/farm_demo.blend"
bl make_unbound --python "$here/make_scene.py" -- "$art/unbound.blend" --unbound

step "reference: frames $frames in one local Blender process (all cores, one OpenBLAS thread)"
OPENBLAS_NUM_THREADS=1 bl reference "$art/farm_demo.blend" \
  --python "$ELASTICA_ROOT/scripts/farm/task.py" -- --first 1 --last 12 \
  --out "$art/reference" --log "$art/reference/logs/frames_1-12.jsonl"
step "the same evaluations with OpenBLAS's default thread count (measured, not asserted)"
(
  unset OPENBLAS_NUM_THREADS
  bl blas-default "$art/farm_demo.blend" \
    --python "$ELASTICA_ROOT/scripts/farm/task.py" -- --first 1 --last 12 --no-render \
    --out "$art/blas-default" --log "$art/blas-default/logs/frames_1-12.jsonl"
)

for t in 1 2; do
  step "farm: frames $frames as 3 array tasks, $t thread(s) each"
  "$ELASTICA_ROOT/scripts/farm-render.sh" "$art/farm_demo.blend" --frames "$frames" --chunk 4 \
    --threads "$t" --out "$art/threads-$t" --wait 2>&1 | tee "$art/submit-$t.log"
  [ -f "$art/threads-$t/farm-check.ok" ] || { farm_log "FAIL: farm run with $t thread(s)"; exit 1; }
  cat "$art/threads-$t/logs/check.out"
  step "comparing the $t-thread frames with the reference, bitwise"
  bl compare-$t --python "$here/compare_frames.py" -- \
    "$art/reference" "$art/threads-$t" 1 12
  grep "compare_frames:" "$art/compare-$t.log"
done

step "comparing evaluated positions and reading the logs"
python3 "$here/check_logs.py" --frames "$frames" --ref "$art/reference" \
  --run "$art/threads-1" 1 3 --run "$art/threads-2" 2 3 --measure "$art/blas-default"

step "a failing task: the check job does not run and --wait fails"
if "$ELASTICA_ROOT/scripts/farm-render.sh" "$art/unbound.blend" --frames 1-2 --chunk 1 \
  --out "$art/failing" --wait >"$art/submit-failing.log" 2>&1; then
  cat "$art/submit-failing.log"
  farm_log "FAIL: a job with an unbound modifier passed"
  exit 1
fi
grep -q "is not bound" "$art/failing/logs/task_0.out" || {
  cat "$art/failing/logs/task_0.out"
  farm_log "FAIL: the failing task did not say why"
  exit 1
}
if [ -e "$art/failing/farm-check.ok" ] || [ -e "$art/failing/contact_sheet.png" ]; then
  farm_log "FAIL: the check job ran after a failed task"
  exit 1
fi
cp "$art/threads-1/contact_sheet.png" "$art/contact_sheet.png"
step "farm test passed (contact sheet $art/contact_sheet.png)"
