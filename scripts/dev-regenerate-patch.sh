#!/usr/bin/env bash
# Developer tool: regenerates patches/blender-3.4.1/0001-discrete-elastica.patch from an edit
# tree that mirrors the files the patch touches (default $BLENDER_CACHE/edit), diffed against
# the pristine source. Edit files there, run this, then scripts/build-blender.sh.
set -euo pipefail
. "$(dirname "$0")/common.sh"
edit="${1:-$BLENDER_CACHE/edit}"
out="$ELASTICA_ROOT/patches/blender-$BLENDER_VERSION/0001-discrete-elastica.patch"
tmp=$(mktemp)
(cd "$edit" && find . -type f | sed 's|^\./||' | LC_ALL=C sort) | while read -r f; do
  if [ -f "$BLENDER_PRISTINE/$f" ]; then a="a/$f"; src="$BLENDER_PRISTINE/$f"; else a="/dev/null"; src=/dev/null; fi
  diff -u --label "$a" --label "b/$f" "$src" "$edit/$f" >>"$tmp" || true
done
{
  echo "Discrete Elastica modifier for Blender $BLENDER_VERSION: DNA, defaults, RNA, registration,"
  echo "bind operator and CMake. The modifier (MOD_discrete_elastica*.c, .h) and the engine"
  echo "(intern/elastica) are copied in by scripts/prepare-blender-source.sh."
  echo
  cat "$tmp"
} >"$out"
rm -f "$tmp"
log "wrote $out ($(grep -c '^+++ ' "$out") files)"
