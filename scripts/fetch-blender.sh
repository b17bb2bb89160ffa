#!/usr/bin/env bash
# Fetches Debian's blender 3.4.1 source package and unpacks the pristine tree at
# $BLENDER_PRISTINE (once).
set -euo pipefail
. "$(dirname "$0")/common.sh"
if [ -f "$BLENDER_PRISTINE/.complete" ]; then
  log "pristine Blender source present at $BLENDER_PRISTINE"
  exit 0
fi
src_list=/etc/apt/sources.list.d/elastica-deb-src.sources
if ! grep -rqs "deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/; then
  uri=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  uri=${uri:-http://deb.debian.org/debian}
  log "adding deb-src entry for bookworm ($uri)"
  $SUDO tee "$src_list" >/dev/null <<EOT
Types: deb-src
URIs: $uri
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOT
  $SUDO apt-get update -qq
fi
$SUDO mkdir -p "$BLENDER_CACHE/dl"
$SUDO chown "$(id -u):$(id -g)" "$BLENDER_CACHE" "$BLENDER_CACHE/dl"
cd "$BLENDER_CACHE/dl"
if ! ls blender_${BLENDER_VERSION}+dfsg.orig.tar.xz >/dev/null 2>&1; then
  log "downloading blender=$BLENDER_DEB_VERSION source package"
  apt-get source --download-only "blender=$BLENDER_DEB_VERSION"
fi
rm -rf "$BLENDER_PRISTINE.tmp"
mkdir -p "$BLENDER_PRISTINE.tmp"
log "unpacking"
tar -xJf "blender_${BLENDER_VERSION}+dfsg.orig.tar.xz" -C "$BLENDER_PRISTINE.tmp" --strip-components=1
touch "$BLENDER_PRISTINE.tmp/.complete"
rm -rf "$BLENDER_PRISTINE"
mv "$BLENDER_PRISTINE.tmp" "$BLENDER_PRISTINE"
log "pristine source at $BLENDER_PRISTINE"
