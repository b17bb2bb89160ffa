#!/usr/bin/env bash
# Configures (once) and builds the patched Blender: lite + Python + OpenSubdiv + X11
# GHOST, Ninja and ccache. Leaves the binary at $BLENDER_BIN (printed at the end).
set -euo pipefail
. "$(dirname "$0")/common.sh"
"$ELASTICA_ROOT/scripts/install-deps.sh"
"$ELASTICA_ROOT/scripts/prepare-blender-source.sh"
mkdir -p "$BLENDER_BUILD" "$CCACHE_DIR"
if [ ! -f "$BLENDER_BUILD/build.ninja" ]; then
  log "configuring Blender in $BLENDER_BUILD"
  cmake -S "$BLENDER_SRC" -B "$BLENDER_BUILD" -G Ninja \
    -C "$BLENDER_SRC/build_files/cmake/config/blender_lite.cmake" \
    -DCMAKE_BUILD_TYPE=Release -DWITH_PYTHON=ON -DWITH_PYTHON_INSTALL=OFF \
    -DWITH_PYTHON_INSTALL_NUMPY=OFF -DWITH_OPENSUBDIV=ON -DWITH_INSTALL_PORTABLE=ON \
    -DWITH_CYCLES=OFF -DWITH_HEADLESS=OFF -DWITH_GHOST_X11=ON -DWITH_GHOST_WAYLAND=OFF \
    -DWITH_BUILDINFO=OFF \
    -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
    -DPYTHON_VERSION=3.11 -DPYTHON_EXECUTABLE=/usr/bin/python3.11 \
    -DPYTHON_INCLUDE_DIR=/usr/include/python3.11 \
    -DPYTHON_LIBRARY=/usr/lib/x86_64-linux-gnu/libpython3.11.so >"$BLENDER_BUILD/configure.log" 2>&1 \
    || { tail -40 "$BLENDER_BUILD/configure.log"; exit 1; }
fi
log "building Blender (ninja -j${ELASTICA_JOBS:-$(nproc)})"
start=$(date +%s)
ninja -C "$BLENDER_BUILD" -j"${ELASTICA_JOBS:-$(nproc)}" >"$BLENDER_BUILD/ninja.log" 2>&1 \
  || { grep -E "error|FAILED" -A5 "$BLENDER_BUILD/ninja.log" | head -80; exit 1; }
ninja -C "$BLENDER_BUILD" install >>"$BLENDER_BUILD/ninja.log" 2>&1
log "Blender built in $(( $(date +%s) - start )) s: $BLENDER_BIN"
ccache -s 2>/dev/null | grep -Ei "hit|miss" | head -4 >&2 || true
