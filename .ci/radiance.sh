#!/bin/sh
# Radiance cross-check (issue 7): installs Radiance from the pyradiance wheel (it ships rtrace,
# oconv, rcalc, ies2rad), exports PATH/RAYPATH and runs the Radiance tests, including the
# ignored ones, printing the per-point and metric differences engine vs rtrace.
# Called by .ci/run after `cargo test --all-targets`; can be run alone from any directory:
#   bash .ci/radiance.sh
# pyradiance goes into a virtual environment, never into the system Python (Debian's is
# "externally managed", PEP 668): $ROADLUX_RADIANCE_VENV, else the $TOOLS/venv that .ci/run also
# uses for hadolint (TOOLS = ${ROADLUX_CI_TOOLS:-$HOME/.cache/roadlux-ci}). PYTHON may name an
# interpreter that already has pyradiance; it is then used as is.
set -eu
cd "$(dirname "$0")/.."

TOOLS="${ROADLUX_CI_TOOLS:-$HOME/.cache/roadlux-ci}"
VENV="${ROADLUX_RADIANCE_VENV:-$TOOLS/venv}"
SPEC='pyradiance>=1.3,<2'

has_pyradiance() { "$1" -c 'import pyradiance' >/dev/null 2>&1; }

# A working venv: python and pip inside it. Debian's python3 needs python3-venv (ensurepip)
# for `python3 -m venv`; install it when we are root with apt-get, as on CI.
make_venv() {
  if "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
    return 0
  fi
  rm -rf "$VENV"
  mkdir -p "$(dirname "$VENV")"
  if ! python3 -m venv "$VENV" 2>/tmp/roadlux-venv.err; then
    cat /tmp/roadlux-venv.err >&2
    rm -rf "$VENV"
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      echo "radiance.sh: python3 -m venv failed; installing python3-venv" >&2
      apt-get update -qq
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
      python3 -m venv "$VENV"
    else
      echo "radiance.sh: cannot create a venv (install python3-venv)" >&2
      exit 2
    fi
  fi
}

if [ -n "${PYTHON:-}" ] && has_pyradiance "$PYTHON"; then
  PY="$PYTHON"
else
  make_venv
  PY="$VENV/bin/python"
  if ! has_pyradiance "$PY"; then
    echo "radiance.sh: installing $SPEC into $VENV"
    "$PY" -m pip install --quiet --disable-pip-version-check "$SPEC"
  fi
fi

RADIANCE_HOME="$("$PY" -c 'import os, pyradiance; print(os.path.dirname(pyradiance.__file__))')"
RADIANCE_BIN="$RADIANCE_HOME/bin"
RAYPATH="$RADIANCE_HOME/lib"
PATH="$RADIANCE_BIN:$PATH"
export RADIANCE_BIN RAYPATH PATH
for t in rtrace oconv rcalc ies2rad; do
  command -v "$t" >/dev/null 2>&1 || { echo "radiance.sh: $t missing in $RADIANCE_BIN" >&2; exit 2; }
done
echo "radiance: $(rtrace -version) from $RADIANCE_BIN ($("$PY" -c 'import importlib.metadata as m; print("pyradiance", m.version("pyradiance"))'))"
cargo test --test radiance -- --include-ignored --nocapture
