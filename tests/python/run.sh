#!/usr/bin/env bash
# The Python package: built with maturin (debug, into a virtual environment under the
# build folder, with gymnasium, numpy, pytest and the mcap readers from PyPI), then its
# tests. Usage: tests/python/run.sh PATH/TO/doorsim
set -euo pipefail
cd "$(dirname "$0")/../.."
doorsim=$(realpath "$1")
venv="$(realpath -m "${CARGO_TARGET_DIR:-target}")/py-venv"
if [ ! -x "$venv/bin/maturin" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "maturin>=1.9,<2" "gymnasium>=1.0,<2" "numpy>=1.24" pytest \
    "mcap==1.6.*" "mcap-ros2-support==0.6.*"
fi
(cd scenarios/python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --quiet)
DOORSIM_BIN="$doorsim" "$venv/bin/python" -m pytest -q tests/python
