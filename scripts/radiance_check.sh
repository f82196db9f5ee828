#!/bin/sh
# Run an exported Radiance scene (roadlux export-radiance SCHEME.json DIR, or the
# POST /v1/export/radiance archive unpacked into DIR) and print a summary per run.
#   scripts/radiance_check.sh DIR
# Radiance: rtrace/oconv/rcalc on PATH, else the pyradiance wheel (pip install pyradiance).
set -eu
if [ $# -ne 1 ] || [ ! -f "$1/run.sh" ]; then
  echo "usage: $0 EXPORT_DIR   (a directory holding run.sh)" >&2
  exit 2
fi
DIR="$1"
if ! command -v rtrace >/dev/null 2>&1; then
  PY="${PYTHON:-python3}"
  HOME_RAD="$("$PY" -c 'import os, pyradiance; print(os.path.dirname(pyradiance.__file__))' 2>/dev/null)" || {
    echo "$0: no rtrace on PATH and no pyradiance (pip install pyradiance)" >&2
    exit 2
  }
  PATH="$HOME_RAD/bin:$PATH"
  RAYPATH="${RAYPATH:-$HOME_RAD/lib}"
fi
if [ -z "${RAYPATH:-}" ]; then
  RAYPATH="$(dirname "$(command -v rtrace)")/../lib"
fi
export PATH RAYPATH
sh "$DIR/run.sh"
echo "run                                   points        mean         min         max"
grep -v '^#' "$DIR/manifest.txt" | while read -r kind name oct n; do
  awk -v name="$name" -v n="$n" '
    { s += $3; if (NR == 1 || $3 < mn) mn = $3; if (NR == 1 || $3 > mx) mx = $3 }
    END { if (NR != n) { printf "%s: %d values, expected %d\n", name, NR, n; exit 1 }
          printf "%-36s %7d %11.5f %11.5f %11.5f\n", name, NR, s / NR, mn, mx }' "$DIR/results/$name.txt"
done
