# Shared settings for the scripts. Sourced, not run.
# Blender's source and build live at one fixed path outside the clone, so that a
# clean clone anywhere reuses the same tree and ccache entries (ccache keys include
# absolute paths).
ELASTICA_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BLENDER_VERSION="3.4.1"
BLENDER_DEB_VERSION="3.4.1+dfsg-2"
BLENDER_CACHE="${ELASTICA_BLENDER_CACHE:-/var/cache/elastica-blender}"
BLENDER_PRISTINE="$BLENDER_CACHE/pristine"   # unpacked orig tarball, never edited
BLENDER_SRC="$BLENDER_CACHE/src"             # patched tree (only changed files touched)
BLENDER_BUILD="$BLENDER_CACHE/build"
BLENDER_BIN="$BLENDER_BUILD/bin/blender"
export CCACHE_DIR="${CCACHE_DIR:-$BLENDER_CACHE/ccache}"
export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-8G}"
export CCACHE_NOHASHDIR=true
export CCACHE_BASEDIR="$BLENDER_CACHE"
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
log() { printf '[elastica] %s\n' "$*" >&2; }
