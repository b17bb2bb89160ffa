#!/usr/bin/env bash
# Builds the patched Blender tree at $BLENDER_SRC from the pristine tree, the patch
# series in patches/blender-3.4.1/ and the project's own sources. Idempotent: the
# patched tree is assembled in a staging folder and synchronised by content
# (rsync --checksum), so re-running never applies a patch twice and only files
# whose content changed get a new mtime (ninja and ccache stay warm).
set -euo pipefail
. "$(dirname "$0")/common.sh"
[ -f "$BLENDER_PRISTINE/.complete" ] || "$ELASTICA_ROOT/scripts/fetch-blender.sh"
stage="$BLENDER_CACHE/stage"
mkdir -p "$stage"
# Staging copy of the pristine tree (hard links would let patch edit the pristine files).
rsync -a --delete --exclude=.complete "$BLENDER_PRISTINE/" "$stage/"
shopt -s nullglob
for p in "$ELASTICA_ROOT"/patches/blender-$BLENDER_VERSION/*.patch; do
  log "applying $(basename "$p")"
  patch -d "$stage" -p1 --forward --no-backup-if-mismatch -s < "$p"
done
# The engine and the modifier, copied in as a fork would carry them.
if [ -d "$ELASTICA_ROOT/source/elastica" ]; then
  mkdir -p "$stage/intern/elastica"
  rsync -a --delete --exclude=CMakeLists.txt "$ELASTICA_ROOT/source/elastica/" "$stage/intern/elastica/"
fi
# The modifier and its bind-data checks (every MOD_discrete_elastica*.c and .h).
for f in "$ELASTICA_ROOT"/source/blender/MOD_discrete_elastica*.[ch]; do
  cp "$f" "$stage/source/blender/modifiers/intern/$(basename "$f")"
done
mkdir -p "$BLENDER_SRC"
# -a without -t: a file whose content is unchanged keeps its mtime (with -t rsync would
# stamp it with the staging copy's fresh one, and ninja would rebuild what includes it)
rsync -rlpgoD --delete --checksum "$stage/" "$BLENDER_SRC/"
log "patched source at $BLENDER_SRC"
