#!/bin/sh
# Schema = behaviour: Schemathesis against the committed openapi/openapi.json, every check
# (`--checks all`), on a roadlux started on a free loopback port. Passes only with 0 server
# errors, 0 undocumented status codes, 0 schema violations (Schemathesis exits non-zero on any
# failed check), at least $ST_MIN_CASES generated test cases, and the server still answering
# /healthz at the end. Bounded: --max-time plus an outer timeout.
# Called by .ci/run after `cargo test --all-targets`; alone: bash .ci/schemathesis.sh
# Schemathesis goes into the venv of .ci/run and .ci/radiance.sh ($TOOLS/venv), cached there.
set -eu
cd "$(dirname "$0")/.."

TOOLS="${ROADLUX_CI_TOOLS:-$HOME/.cache/roadlux-ci}"
VENV="${ROADLUX_SCHEMATHESIS_VENV:-$TOOLS/venv}"
SPEC='schemathesis>=4.32,<5'
MAX_TIME="${ST_MAX_TIME:-210}"
MIN_CASES="${ST_MIN_CASES:-2000}"
OUT="${TMPDIR:-/tmp}/roadlux-schemathesis.$$"
mkdir -p "$OUT"

if ! "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
  rm -rf "$VENV"
  mkdir -p "$(dirname "$VENV")"
  if ! python3 -m venv "$VENV"; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      apt-get update -qq
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
      python3 -m venv "$VENV"
    else
      echo "schemathesis.sh: cannot create a venv (install python3-venv)" >&2
      exit 2
    fi
  fi
fi
if ! "$VENV/bin/schemathesis" --version >/dev/null 2>&1; then
  echo "schemathesis.sh: installing $SPEC into $VENV"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "$SPEC"
fi
"$VENV/bin/schemathesis" --version

cargo build --locked --bin roadlux
BIN="${CARGO_TARGET_DIR:-target}/debug/roadlux"

# Port 0: the server prints the address it got.
"$BIN" serve --addr 127.0.0.1:0 >"$OUT/server.out" 2>"$OUT/server.log" &
PID=$!
trap 'kill "$PID" 2>/dev/null || true' EXIT
URL=""
i=0
while [ $i -lt 100 ] && [ -z "$URL" ]; do
  URL="$(sed -n 's/^roadlux listening on \(http:[^ ]*\)$/\1/p' "$OUT/server.out")"
  [ -n "$URL" ] || sleep 0.1
  i=$((i + 1))
done
[ -n "$URL" ] || { echo "schemathesis.sh: the server did not start" >&2; cat "$OUT/server.log" >&2; exit 2; }
echo "schemathesis.sh: roadlux at $URL"

run_st() {
  rc=0
  timeout $((MAX_TIME + 120)) "$VENV/bin/schemathesis" --no-color \
    --config-file .ci/schemathesis.toml run openapi/openapi.json \
    --url "$URL" --checks all --max-time "$MAX_TIME" --workers 2 \
    --request-timeout 20 --generation-database none \
    >"$OUT/report.txt" 2>&1 || rc=$?
}
run_st
# Schemathesis 4.32 on CPython 3.11 sometimes stops a phase with an internal "Runtime Error"
# (hypothesis' lambda-source AST parsing, "AST constructor recursion depth mismatch"): a fault
# of the tool, not an answer of the server. Such a run, with no failed check, is run once more;
# a failed check is never retried.
if [ "$rc" != 0 ] && ! grep -q '^Failures:' "$OUT/report.txt" \
   && grep -q 'AST constructor recursion depth mismatch' "$OUT/report.txt"; then
  echo "schemathesis.sh: internal Schemathesis error, no failed check; running once more"
  cp "$OUT/report.txt" "$OUT/report-1.txt"
  run_st
fi
tail -n 60 "$OUT/report.txt"

cases="$(sed -n 's/^ *\([0-9][0-9]*\) generated.*/\1/p' "$OUT/report.txt" | tail -n 1)"
cases="${cases:-0}"
alive=0
curl -sf "$URL/healthz" >/dev/null 2>&1 && alive=1
echo "schemathesis.sh: $cases test cases generated, exit $rc, server alive after the run: $alive"
if [ "$alive" != 1 ]; then
  echo "schemathesis.sh: the server no longer answers /healthz" >&2
  tail -n 40 "$OUT/server.log" >&2
  exit 1
fi
[ "$rc" = 0 ] || exit "$rc"
if [ "$cases" -lt "$MIN_CASES" ]; then
  echo "schemathesis.sh: only $cases test cases, at least $MIN_CASES wanted" >&2
  exit 1
fi
