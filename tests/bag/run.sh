#!/usr/bin/env bash
# doorsim's ROS 2 bags read by an independent reader (`mcap` + `mcap-ros2-support` from
# PyPI, in a virtual environment under the build folder): a laser trial and a camera trial.
# Usage: tests/bag/run.sh PATH/TO/doorsim
set -euo pipefail
cd "$(dirname "$0")/../.."
doorsim=$(realpath "$1")
venv="${CARGO_TARGET_DIR:-target}/bag-venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "mcap==1.6.*" "mcap-ros2-support==0.6.*"
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$doorsim" run scenarios/suites/smoke/laser_partly_open.toml --trials 1 --pipeline laser \
  --out "$tmp/laser" --bag "$tmp/bags" > /dev/null
"$doorsim" run tests/fixtures/camera_door.toml --trials 1 --pipeline depth \
  --out "$tmp/camera" --bag "$tmp/bags" > /dev/null
"$venv/bin/python" tests/bag/check_bag.py "$tmp/bags/laser_partly_open__laser__trial00000.mcap"
"$venv/bin/python" tests/bag/check_bag.py "$tmp/bags"/e2e_camera_door__depth__trial00000.mcap --expect-camera
