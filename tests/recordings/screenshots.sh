#!/usr/bin/env bash
# Screenshots of doorsim recordings in the real Rerun viewer, headless.
#
#   tests/recordings/screenshots.sh [path/to/doorsim] [OUT_DIR]
#
# Installs what the viewer needs to run without a display or GPU when it is missing
# (Debian's mesa-vulkan-drivers for Vulkan lavapipe — on GL llvmpipe the viewer refuses
# R32Float — and xvfb; the viewer itself from PyPI, rerun-sdk 0.36.3), records a failed
# trial of the laser pipeline and a camera trial, and saves one screenshot of each with
# the viewer's own `--screenshot-to`. Writes OUT_DIR/{laser_failure,camera}.png.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
doorsim="$(realpath "${1:-$root/target/release/doorsim}")"
out="$(realpath -m "${2:-$root/target/screenshots}")"
mkdir -p "$out"

if ! dpkg -s mesa-vulkan-drivers xvfb >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 xvfb >/dev/null ||
    { apt-get update >/dev/null && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 xvfb >/dev/null; }
fi
command -v rerun >/dev/null || pip install -q rerun-sdk==0.36.3

work="$(mktemp -d)"
trap 'rm -rf "$work"; [ -n "${xvfb:-}" ] && kill "$xvfb" 2>/dev/null || true' EXIT
"$doorsim" run smoke --scenario narrow_door_open --pipeline laser --trials 10 \
  --record-failures --out "$work/laser" >/dev/null
"$doorsim" run "$root/tests/fixtures/camera_door.toml" --trials 1 \
  --record "$work/camera/recordings" --out "$work/camera" >/dev/null

Xvfb :97 -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
sleep 2
# A fresh viewer state: a blueprint the viewer stored from an earlier session for the
# "doorsim" application would replace the recording's own.
export DISPLAY=:97 WGPU_BACKEND=vulkan XDG_RUNTIME_DIR="$work" XDG_DATA_HOME="$work/data" \
  XDG_CONFIG_HOME="$work/config"
chmod 700 "$work"
shoot() {
  # The viewer exits once the screenshot is written (with a status of its own).
  timeout 180 rerun --window-size 1600x1000 --screenshot-to "$2" "$1" >/dev/null 2>&1 || true
  [ -s "$2" ] || { echo "no screenshot of $1" >&2; exit 1; }
  echo "wrote $2"
}
shoot "$(ls "$work"/laser/recordings/*.rrd | head -1)" "$out/laser_failure.png"
shoot "$(ls "$work"/camera/recordings/*.rrd | head -1)" "$out/camera.png"
