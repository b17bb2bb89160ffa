#!/usr/bin/env bash
# A large bind as a job in a Blender window under Xvfb (see bench/blender_bind_ui.py): writes
# out/bench/blender_bind_ui.md. Extra arguments go to the script, e.g. --verts 361201
# --cancels ordering-mid. About 4 minutes and 2.5 GiB at the default 1M vertices.
set -euo pipefail
. "$(dirname "$0")/../scripts/common.sh"
[ -x "$ELASTICA_ROOT/build/elastica" ] || "$ELASTICA_ROOT/scripts/build-engine.sh"
[ -x "$BLENDER_BIN" ] || "$ELASTICA_ROOT/scripts/build-blender.sh"
out="$ELASTICA_ROOT/out/bench"
mkdir -p "$out"
# A file on the command line keeps the splash screen away.
"$BLENDER_BIN" --background --factory-startup --python-expr \
  "import bpy; bpy.ops.wm.save_as_mainfile(filepath='$out/blender_bind_ui_empty.blend')" >/dev/null
ELASTICA_CLI="$ELASTICA_ROOT/build/elastica" xvfb-run -a -s "-screen 0 1600x900x24" \
  "$BLENDER_BIN" --factory-startup "$out/blender_bind_ui_empty.blend" \
  --python "$ELASTICA_ROOT/bench/blender_bind_ui.py" -- --out "$out/blender_bind_ui.md" "$@"
