#!/usr/bin/env bash
# Runs the Blender regression tests with the patched Blender. Each script runs in its own
# `blender --background --factory-startup` process; a test fails on a Python failure, a
# crash, or when Blender reports unfreed memory blocks at exit.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
. "$here/../../scripts/common.sh"
BL="${ELASTICA_BLENDER:-$BLENDER_BIN}"
export ELASTICA_ARTIFACTS="${ELASTICA_ARTIFACTS:-$ELASTICA_ROOT/out/tests}"
export ELASTICA_CLI="${ELASTICA_CLI:-$ELASTICA_ROOT/build/elastica}"
mkdir -p "$ELASTICA_ARTIFACTS"
failures=0

run_blender() { # name, then blender arguments
  local name="$1"; shift
  local logf="$ELASTICA_ARTIFACTS/$name.log"
  local start=$(date +%s)
  xvfb-run -a -s "-screen 0 ${XVFB_SIZE:-1600x900}x24" "$BL" "$@" >"$logf" 2>&1
  local rc=$?
  local verdict=PASS
  if [ $rc -ne 0 ]; then verdict="FAIL (exit $rc)"; fi
  if grep -q "Not freed memory blocks" "$logf"; then
    verdict="FAIL (unfreed memory: $(grep -m1 'Not freed memory blocks' "$logf"))"
  fi
  if [ "$verdict" != PASS ]; then
    failures=$((failures + 1))
    echo "---- $name log ----"; tail -60 "$logf"; echo "-------------------"
  fi
  printf '%-28s %s (%ss)\n' "$name" "$verdict" "$(( $(date +%s) - start ))"
}

common=(--background --factory-startup --debug-memory --python-exit-code 1)
run_blender ops        "${common[@]}" --python "$here/test_ops.py"
run_blender reference  "${common[@]}" --python "$here/test_reference.py"
run_blender reload     --background --factory-startup --debug-memory --python-exit-code 1 \
  "$ELASTICA_ARTIFACTS/reference.blend" --python "$here/test_reload.py"
# Several handles (issue 8): two keyframed empties; the saved file re-evaluated in a second
# process (fast path from the saved basis, no factorization); an older one-handle file.
run_blender handles    "${common[@]}" --python "$here/test_handles.py"
run_blender handles_reload "${common[@]}" "$ELASTICA_ARTIFACTS/handles.blend" \
  --python "$here/test_handles_reload.py"
run_blender legacy_file "${common[@]}" "$here/data/legacy_one_handle.blend" \
  --python "$here/test_legacy_file.py"
run_blender errors     "${common[@]}" --python "$here/test_errors.py"
# After bind, evaluations skip the key's O(n) check when the depsgraph shows nothing changed;
# a triangulation, handle group or soft weight changed after bind must still be seen.
run_blender key_change "${common[@]}" --python "$here/test_key_change.py"
run_blender stack      "${common[@]}" --python "$here/test_stack.py"
# Three bound objects evaluated together (the depsgraph uses several threads) give the bits
# each gives alone.
run_blender objects    "${common[@]}" --python "$here/test_objects.py"
run_blender copy_apply "${common[@]}" --python "$here/test_copy_apply.py"
run_blender render     "${common[@]}" --python "$here/test_render.py"
# Damaged bind data (issue 9): written by Blender, damaged in known ways, each case loaded in
# a new process; the short rest-coordinate and basis blocks also under valgrind memcheck (about
# 35 s each; any invalid access fails them). ELASTICA_VALGRIND=0 skips those runs.
run_blender damaged_write "${common[@]}" --python "$here/test_damaged_write.py"
while read -r case expect; do
  run_blender "damaged_$case" "${common[@]}" "$ELASTICA_ARTIFACTS/damaged/$case.blend" \
    --python "$here/test_damaged_read.py" -- "$case" "$expect"
done < <(cat "$ELASTICA_ARTIFACTS/damaged/cases.txt" 2>/dev/null || echo "cases.txt missing")
if [ "${ELASTICA_VALGRIND:-1}" = 1 ]; then
  BL_PLAIN="$BL"
  BL="valgrind"
  for case in short_block short_basis; do
    PYTHONMALLOC=malloc run_blender "damaged_${case}_valgrind" --tool=memcheck --error-exitcode=3 \
      --leak-check=no --num-callers=30 "$BL_PLAIN" "${common[@]}" \
      "$ELASTICA_ARTIFACTS/damaged/$case.blend" --python "$here/test_damaged_read.py" -- "$case" damaged
  done
  BL="$BL_PLAIN"
fi
# The UI test opens a real window (no --background) under Xvfb, on a scene saved first.
run_blender ui_scene   "${common[@]}" --python "$here/test_ui_window.py"
XVFB_SIZE=2400x1300 run_blender ui_window  --factory-startup --debug-memory --python-exit-code 1 \
  "$ELASTICA_ARTIFACTS/ui_scene.blend" --python "$here/test_ui_window.py"
# A large bind as a job, in a window: progress, Esc cancels, the window keeps running (a file
# on the command line keeps the splash screen away; the test replaces its objects).
run_blender bind_job   --factory-startup --debug-memory --python-exit-code 1 \
  "$ELASTICA_ARTIFACTS/ui_scene.blend" --python "$here/test_bind_job.py"
if [ $failures -ne 0 ]; then
  echo "$failures Blender test group(s) failed"
  exit 1
fi
echo "all Blender tests passed; artifacts in $ELASTICA_ARTIFACTS"
