#!/usr/bin/env bash
# doorsim's ROS 2 bags read by an independent reader (`mcap` + `mcap-ros2-support` from
# PyPI, in a virtual environment under the build folder): a laser trial and a camera
# (VDT, pan-tilt head, sonar ring) trial; then the camera bag replayed through its stack.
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
"$doorsim" run scenarios/suites/seed001/seed001_short_range.toml --trial 2 --pipeline vdt \
  --out "$tmp/vdt" --bag "$tmp/bags" > /dev/null
"$venv/bin/python" tests/bag/check_bag.py "$tmp/bags/laser_partly_open__laser__trial00000.mcap"
vdt_bag="$tmp/bags/seed001_short_range__vdt__trial00002.mcap"
"$venv/bin/python" tests/bag/check_bag.py "$vdt_bag" --expect-camera
# Through ROS messages the camera mount is a quaternion and times are nanoseconds: the
# replayed base commands agree with the live ones to rounding, not bit for bit. The VDT's
# multi-view refinement (perception/src/vdt/refine.rs) solves for the door pose with the
# camera's bias and focal scale, directions the first frames barely fix, and it magnifies
# that rounding about a million times: 1.5e-14 rad/s with the orientation frozen, 3.0e-8
# rad/s with it refined (seed001_short_range trial 2). So the bound here is 1e-6, not the
# laser replays' 1e-9 (tests/e2e/bag.rs).
line=$("$doorsim" replay "$vdt_bag")
echo "$line"
"$venv/bin/python" - "$line" <<'PY'
import re, sys
line = sys.argv[1]
if ": 0 differ from the log" in line:
    sys.exit(0)
m = re.search(r"largest base difference (\S+) m/s, (\S+) rad/s", line)
if not m or max(float(m[1]), float(m[2])) > 1e-6:
    sys.exit(f"the replayed VDT commands differ from the bag's: {line}")
PY
