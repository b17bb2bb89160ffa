#!/usr/bin/env bash
# Runs every test: installs the packages, checks the C formatting, builds the engine (plain,
# warnings as errors, and ASan/UBSan) and runs its CTest suite in both, runs the mutation
# check (tests/mutation, about 2 minutes), fuzzes the CLI's readers and the modifier's
# bind-data checks (tests/fuzz, about 5 minutes), builds the patched Blender and runs the Blender regression tests (background
# and under Xvfb), then the render-farm test on a one-node Slurm cluster it starts itself
# (tests/farm, about 2 minutes). Artifacts (logs, screenshot, render, fuzzing logs, farm
# frames) go to out/tests/.
set -euo pipefail
. "$(dirname "$0")/common.sh"
"$ELASTICA_ROOT/scripts/install-deps.sh"
log "format check (clang-format --dry-run --Werror on every C file)"
"$ELASTICA_ROOT/scripts/check-format.sh"
log "building the engine"
"$ELASTICA_ROOT/scripts/build-engine.sh" --asan
log "engine tests"
ctest --test-dir "$ELASTICA_ROOT/build" --output-on-failure
log "engine tests under AddressSanitizer + UndefinedBehaviorSanitizer"
ASAN_OPTIONS=detect_leaks=1 ctest --test-dir "$ELASTICA_ROOT/build-asan" --output-on-failure
log "mutation check (every mutant in tests/mutation/mutants.txt must fail a test)"
"$ELASTICA_ROOT/tests/mutation/run.sh"
log "fuzzing the CLI's readers and the .blend bind-data checks (libFuzzer: OFF, OBJ, PLY, index and weight files, bind data; 40 s each)"
nice sh "$ELASTICA_ROOT/tests/fuzz/run.sh" "$ELASTICA_ROOT/out/tests/fuzz" 40
log "building Blender"
"$ELASTICA_ROOT/scripts/build-blender.sh"
log "Blender regression tests"
"$ELASTICA_ROOT/tests/blender/run.sh"
log "render farm test (a one-node Slurm cluster on this machine)"
"$ELASTICA_ROOT/tests/farm/run.sh"
log "all tests passed"
