#!/bin/sh
# Radiance cross-check (issue 7): installs Radiance from the pyradiance wheel (it ships rtrace,
# oconv, rcalc, ies2rad), exports PATH/RAYPATH and runs the Radiance tests, including the
# ignored ones. Called by .ci/run; can be run alone from the repository root.
set -eu
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
if ! "$PY" -c 'import pyradiance' 2>/dev/null; then
  "$PY" -m pip install --quiet 'pyradiance>=1.3,<2'
fi
RADIANCE_HOME="$("$PY" -c 'import os, pyradiance; print(os.path.dirname(pyradiance.__file__))')"
RADIANCE_BIN="$RADIANCE_HOME/bin"
RAYPATH="$RADIANCE_HOME/lib"
PATH="$RADIANCE_BIN:$PATH"
export RADIANCE_BIN RAYPATH PATH
echo "radiance: $(rtrace -version) from $RADIANCE_BIN"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}"
cargo test --test radiance -- --include-ignored --nocapture
