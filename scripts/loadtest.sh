#!/usr/bin/env bash
# Load test of POST /v1/evaluate on the standard example, loopback only, bounded in time.
#
#   scripts/loadtest.sh [DURATION] [CONCURRENCY]      (defaults: 10s, 16)
#
# Builds the release binary (or uses $ROADLUX_BIN), starts it on 127.0.0.1 with the default
# limits, runs the load generator (installed from Debian when missing), prints requests/s,
# latency percentiles, the status codes, the CPU time per request of the server and of the
# generator (user + system, from /proc and time(1): on a shared host they vary less than
# requests/s), the server's share by threads (I/O, calculation pool), the load average and the
# server's peak RSS, then stops the server it started.
#
# ROADLUX_LOADGEN=hey (default) or wrk: wrk (one thread by default, ROADLUX_WRK_THREADS) is an
# event loop in C and takes a fraction of hey's CPU per request, which on a 2-core host
# leaves more of the cores to the server (docs/PERFORMANCE.md, "HTTP throughput").
# ROADLUX_LOADTEST_SERVER=no: run the generator only, against a server already listening on
# ROADLUX_LOADTEST_PORT whose pid is ROADLUX_LOADTEST_PID (for the server's CPU figures), so
# that several generators can be measured against the same server.
set -euo pipefail
cd "$(dirname "$0")/.."

DURATION="${1:-10s}"
CONC="${2:-16}"
PORT="${ROADLUX_LOADTEST_PORT:-18089}"
BODY="${ROADLUX_LOADTEST_BODY:-examples/two-lane-m-class.json}"
LOADGEN="${ROADLUX_LOADGEN:-hey}"
WRK_THREADS="${ROADLUX_WRK_THREADS:-1}"

case "$LOADGEN" in
    hey | wrk) ;;
    *) echo "loadtest: ROADLUX_LOADGEN is hey or wrk, not $LOADGEN" >&2; exit 1 ;;
esac

if ! command -v "$LOADGEN" >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        apt-get install -y -qq "$LOADGEN" >/dev/null || { apt-get update -qq && apt-get install -y -qq "$LOADGEN" >/dev/null; }
    else
        echo "loadtest: needs $LOADGEN (apt-get install $LOADGEN)" >&2
        exit 1
    fi
fi

if [ "${ROADLUX_LOADTEST_SERVER:-yes}" = no ]; then
    SERVER="${ROADLUX_LOADTEST_PID:?ROADLUX_LOADTEST_SERVER=no needs ROADLUX_LOADTEST_PID}"
else
    if [ -z "${ROADLUX_BIN:-}" ]; then
        cargo build --release --locked --bin roadlux
        ROADLUX_BIN="${CARGO_TARGET_DIR:-target}/release/roadlux"
    fi
    "$ROADLUX_BIN" serve --addr "127.0.0.1:$PORT" >/dev/null 2>"${TMPDIR:-/tmp}/roadlux-loadtest.log" &
    SERVER=$!
    trap 'kill "$SERVER" 2>/dev/null; wait "$SERVER" 2>/dev/null || true' EXIT
    for _ in $(seq 100); do
        if "$ROADLUX_BIN" healthcheck --addr "127.0.0.1:$PORT" 2>/dev/null; then break; fi
        sleep 0.05
    done
fi

# One request first: the answer must be 200 and a result, or the figures mean nothing.
code=$(curl -s -o /dev/null -w '%{http_code}' -H 'content-type: application/json' \
    --data-binary "@$BODY" "http://127.0.0.1:$PORT/v1/evaluate")
[ "$code" = 200 ] || { echo "loadtest: warm-up request answered $code" >&2; exit 1; }

# CPU seconds (user + system) the server has used so far, from /proc/PID/stat (fields 14, 15).
server_cpu_s() {
    awk -v hz="$(getconf CLK_TCK)" '{ printf "%.3f", ($14 + $15) / hz }' "/proc/$SERVER/stat"
}

# CPU seconds (user + system) per thread group so far: "io pool other" (thread names
# roadlux-io*, roadlux-sync*, the rest).
thread_cpu_s() {
    for t in /proc/$SERVER/task/*; do
        printf '%s ' "$(cat "$t/comm")"
        cut -d' ' -f14,15 "$t/stat" 2>/dev/null || echo "0 0"
    done | awk -v hz="$(getconf CLK_TCK)" '{ c = ($2 + $3) / hz }
        $1 ~ /^roadlux-io/ { io += c; next } $1 ~ /^roadlux-sync/ { pool += c; next } { other += c }
        END { printf "%.3f %.3f %.3f", io, pool, other }'
}

OUT="${TMPDIR:-/tmp}/roadlux-loadtest.txt"
URL="http://127.0.0.1:$PORT/v1/evaluate"

# hey: its own summary, latency distribution and status codes.
run_hey() {
    echo "== hey -z $DURATION -c $CONC POST /v1/evaluate ($BODY)"
    { time hey -z "$DURATION" -c "$CONC" -m POST -T application/json -D "$BODY" "$URL" >"$OUT"; } 2>"$OUT.time"
    sed -n '/Summary/,/Requests\/sec/p;/Latency distribution/,/99%/p;/Status code/,$p' "$OUT"
    answered=$(awk '/^  \[[0-9]+\]/ { n += $2 } END { print n + 0 }' "$OUT")
}

# wrk: the body from scripts/loadtest-wrk.lua, latency percentiles from --latency, and the
# script's own summary line (answers, answers with status >= 400, socket errors).
run_wrk() {
    echo "== wrk -t $WRK_THREADS -c $CONC -d $DURATION --latency POST /v1/evaluate ($BODY)"
    { time wrk -t "$WRK_THREADS" -c "$CONC" -d "$DURATION" --latency \
        -s scripts/loadtest-wrk.lua "$URL" -- "$BODY" >"$OUT"; } 2>"$OUT.time"
    sed -n '/Latency Distribution/,/99%/p;/requests in/,$p' "$OUT"
    answered=$(awk '$1 == "loadtest-wrk:" { for (i = 2; i <= NF; i++) if ($i ~ /^answers=/) { sub("answers=", "", $i); print $i } }' "$OUT")
    answered="${answered:-0}"
}

echo "== load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
cpu0=$(server_cpu_s)
threads0=$(thread_cpu_s)
TIMEFORMAT='%U %S'
"run_$LOADGEN"
cpu1=$(server_cpu_s)
threads1=$(thread_cpu_s)
if [ "$answered" -gt 0 ]; then
    awk -v a="$cpu0" -v b="$cpu1" -v n="$answered" -v t="$(cat "$OUT.time")" -v g="$LOADGEN" 'BEGIN {
        split(t, h, " ");
        printf "== CPU per request: server %.0f µs, %s %.0f µs (user + system, %d answers)\n",
            (b - a) / n * 1e6, g, (h[1] + h[2]) / n * 1e6, n }'
    awk -v a="$threads0" -v b="$threads1" -v n="$answered" 'BEGIN {
        split(a, x, " "); split(b, y, " ");
        printf "== server CPU per request by threads: I/O %.0f µs, calculation pool %.0f µs, other %.0f µs\n",
            (y[1] - x[1]) / n * 1e6, (y[2] - x[2]) / n * 1e6, (y[3] - x[3]) / n * 1e6 }'
fi
echo "== load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

rss_kb=$(awk '/VmHWM/ {print $2}' "/proc/$SERVER/status")
echo "== server peak RSS: $((rss_kb / 1024)) MiB ($rss_kb kB)"
curl -s "http://127.0.0.1:$PORT/metrics" | grep -E '^roadlux_(evaluations_total|rejected_busy_total|inline_photometry_cache_total)' || true
