#!/usr/bin/env bash
# Load test of POST /v1/evaluate on the standard example, loopback only, bounded in time.
#
#   scripts/loadtest.sh [DURATION] [CONCURRENCY]      (defaults: 10s, 16)
#
# Builds the release binary (or uses $ROADLUX_BIN), starts it on 127.0.0.1 with the default
# limits, runs `hey` (installed from Debian when missing), prints requests/s, latency
# percentiles, the status codes, the CPU time per request of the server and of `hey` (user +
# system, from /proc and time(1): on a shared host they vary less than requests/s), the
# server's share by threads (I/O, calculation pool), the load average and the server's peak
# RSS, then stops the server it started.
set -euo pipefail
cd "$(dirname "$0")/.."

DURATION="${1:-10s}"
CONC="${2:-16}"
PORT="${ROADLUX_LOADTEST_PORT:-18089}"
BODY="${ROADLUX_LOADTEST_BODY:-examples/two-lane-m-class.json}"

if ! command -v hey >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        apt-get install -y -qq hey >/dev/null || { apt-get update -qq && apt-get install -y -qq hey >/dev/null; }
    else
        echo "loadtest: needs hey (apt-get install hey)" >&2
        exit 1
    fi
fi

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
echo "== load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== hey -z $DURATION -c $CONC POST /v1/evaluate ($BODY)"
cpu0=$(server_cpu_s)
threads0=$(thread_cpu_s)
TIMEFORMAT='%U %S'
{ time hey -z "$DURATION" -c "$CONC" -m POST -T application/json -D "$BODY" \
    "http://127.0.0.1:$PORT/v1/evaluate" >"$OUT"; } 2>"$OUT.time"
cpu1=$(server_cpu_s)
threads1=$(thread_cpu_s)
sed -n '/Summary/,/Requests\/sec/p;/Latency distribution/,/99%/p;/Status code/,$p' "$OUT"
answered=$(awk '/^  \[[0-9]+\]/ { n += $2 } END { print n + 0 }' "$OUT")
if [ "$answered" -gt 0 ]; then
    awk -v a="$cpu0" -v b="$cpu1" -v n="$answered" -v t="$(cat "$OUT.time")" 'BEGIN {
        split(t, h, " ");
        printf "== CPU per request: server %.0f µs, hey %.0f µs (user + system, %d answers)\n",
            (b - a) / n * 1e6, (h[1] + h[2]) / n * 1e6, n }'
    awk -v a="$threads0" -v b="$threads1" -v n="$answered" 'BEGIN {
        split(a, x, " "); split(b, y, " ");
        printf "== server CPU per request by threads: I/O %.0f µs, calculation pool %.0f µs, other %.0f µs\n",
            (y[1] - x[1]) / n * 1e6, (y[2] - x[2]) / n * 1e6, (y[3] - x[3]) / n * 1e6 }'
fi
echo "== load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

rss_kb=$(awk '/VmHWM/ {print $2}' "/proc/$SERVER/status")
echo "== server peak RSS: $((rss_kb / 1024)) MiB ($rss_kb kB)"
curl -s "http://127.0.0.1:$PORT/metrics" | grep -E '^roadlux_(evaluations_total|rejected_busy_total|inline_photometry_cache_total)' || true
