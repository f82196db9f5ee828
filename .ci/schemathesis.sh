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

# Two passes: every operation but the batch with every check, then the batch without
# negative_data_rejection. A batch validates its items one by one by design (an item whose
# values are out of bounds is that item's problem, and the batch is still accepted), which the
# per-operation setting in .ci/schemathesis.toml does not switch off in every phase.

# Workers are threads. CPython 3.11 keeps the AST constructor's recursion depth in state shared
# by every thread (CPython gh-106905), and hypothesis describes each `.filter(lambda ...)` by
# parsing the lambda's whole module: two workers parsing at once, with a garbage collection
# switching threads in between, end a phase with "SystemError: AST constructor recursion depth
# mismatch" (seen in CI on POST /v1/photometry; .ci/ast_thread_race.py: 2 threads fail on 3.11.7,
# 1 thread never, 3.12.1 and 3.13.0 never). So one worker on Python < 3.12, two from 3.12 on.
WORKERS="$("$VENV/bin/python" -c 'import sys; print(2 if sys.version_info >= (3, 12) else 1)')"
echo "schemathesis.sh: $WORKERS worker(s) on $("$VENV/bin/python" -c 'import platform; print(platform.python_version())')"
run_st() {  # report, max time, selection and check options...
  local report=$1 max=$2
  shift 2
  local r=0
  timeout $((max + 120)) "$VENV/bin/schemathesis" --no-color \
    --config-file .ci/schemathesis.toml run openapi/openapi.json \
    --url "$URL" --checks all --max-time "$max" --workers "$WORKERS" \
    --request-timeout 20 --generation-database none "$@" \
    >"$report" 2>&1 || r=$?
  return $r
}
# Should that internal "Runtime Error" still stop a phase (a fault of the tool, not an answer
# of the server), the run, with no failed check, is run once more; a failed check is never
# retried.
run_pass() {  # report, max time, options...
  local report=$1
  local r=0
  run_st "$@" || r=$?
  if [ "$r" != 0 ] && ! grep -q '^Failures:' "$report" \
     && grep -q 'AST constructor recursion depth mismatch' "$report"; then
    echo "schemathesis.sh: internal Schemathesis error, no failed check; running once more"
    cp "$report" "$report.1"
    r=0
    run_st "$@" || r=$?
  fi
  return $r
}
rc=0
run_pass "$OUT/report.txt" $((MAX_TIME - 40)) --exclude-operation-id submit_batch || rc=$?
rc_batch=0
run_pass "$OUT/report-batch.txt" 40 --include-operation-id submit_batch \
  --exclude-checks negative_data_rejection || rc_batch=$?
tail -n 60 "$OUT/report-batch.txt"
[ "$rc" = 0 ] && rc=$rc_batch
tail -n 60 "$OUT/report.txt"

count() { sed -n 's/^ *\([0-9][0-9]*\) generated.*/\1/p' "$1" | tail -n 1; }
c1="$(count "$OUT/report.txt")"; c2="$(count "$OUT/report-batch.txt")"
cases=$(( ${c1:-0} + ${c2:-0} ))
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
