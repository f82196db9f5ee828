#!/usr/bin/env bash
# Load test of POST /v1/evaluate on the standard example, loopback only, bounded in time.
#
#   scripts/loadtest.sh [DURATION] [CONCURRENCY]      (defaults: 10s, 16)
#
# Builds the release binary (or uses $ROADLUX_BIN), starts it on 127.0.0.1 with the default
# limits, runs `hey` (installed from Debian when missing), prints requests/s, latency
# percentiles, the status codes and the server's peak RSS, then stops the server it started.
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

echo "== hey -z $DURATION -c $CONC POST /v1/evaluate ($BODY)"
hey -z "$DURATION" -c "$CONC" -m POST -T application/json -D "$BODY" \
    "http://127.0.0.1:$PORT/v1/evaluate" | tee "${TMPDIR:-/tmp}/roadlux-loadtest.txt" \
    | sed -n '/Summary/,/Latency distribution/p;/Latency distribution/,/Details/p;/Status code/,$p'

rss_kb=$(awk '/VmHWM/ {print $2}' "/proc/$SERVER/status")
echo "== server peak RSS: $((rss_kb / 1024)) MiB ($rss_kb kB)"
curl -s "http://127.0.0.1:$PORT/metrics" | grep -E '^roadlux_(evaluations_total|rejected_busy_total)' || true
