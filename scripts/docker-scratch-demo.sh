#!/usr/bin/env bash
# Runs roadlux as a FROM scratch container built from the static musl binary, without pulling
# any image (the runtime stage of ./Dockerfile, fed with a binary built on the host).
#
#   scripts/docker-scratch-demo.sh          (needs a running docker daemon: apt-get install docker.io; dockerd &)
#
# Builds the musl binary if missing, builds the image `roadlux:scratch`, starts it on
# 127.0.0.1:18090, checks /healthz, evaluates an example over HTTP, shows the container's
# user, health status and size, then removes the container.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET_DIR="${CARGO_TARGET_DIR:-target}"
BIN="$TARGET_DIR/x86_64-unknown-linux-musl/release/roadlux"
if [ ! -x "$BIN" ]; then
    rustup target add x86_64-unknown-linux-musl
    cargo build --release --locked --target x86_64-unknown-linux-musl --bin roadlux
fi
CTX="$(mktemp -d)"
trap 'rm -rf "$CTX"; docker rm -f roadlux-demo >/dev/null 2>&1 || true' EXIT
cp "$BIN" "$CTX/roadlux"
mkdir -m 0700 "$CTX/data"
# The runtime stage of ./Dockerfile, verbatim from its FROM scratch line on, with the binary
# and the empty data directory copied from the build context instead of the builder stage.
sed -n '/^FROM scratch/,$p' Dockerfile \
    | sed -e 's#^COPY --from=build /out/roadlux /roadlux#COPY roadlux /roadlux#' \
          -e 's#^COPY --from=build \(--chown=[0-9:]* \)\{0,1\}/out/data /data#COPY \1data /data#' \
    > "$CTX/Dockerfile"
if grep -q -- '--from=build' "$CTX/Dockerfile"; then
    echo "docker-scratch-demo.sh: the runtime stage copies something else from the builder:" >&2
    grep -- '--from=build' "$CTX/Dockerfile" >&2
    exit 1
fi
docker build -q -t roadlux:scratch "$CTX"
docker run -d --name roadlux-demo -p 127.0.0.1:18090:8080 roadlux:scratch >/dev/null
for _ in $(seq 50); do
    curl -sf http://127.0.0.1:18090/healthz >/dev/null && break
    sleep 0.1
done
echo "== GET /healthz: $(curl -s -w ' %{http_code}' http://127.0.0.1:18090/healthz)"
echo "== POST /v1/evaluate examples/two-lane-m-class.json:"
curl -s -H 'content-type: application/json' --data-binary @examples/two-lane-m-class.json \
    http://127.0.0.1:18090/v1/evaluate \
    | python3 -c 'import json,sys; r=json.load(sys.stdin); a=r["areas"][1]; print(" ", a["id"], a["compliance"]["class"], "pass" if a["compliance"]["pass"] else "FAIL", "Lav", round(a["luminance"]["lav"], 3))'
echo "== user: $(docker inspect -f '{{.Config.User}}' roadlux-demo), image size: $(docker image inspect -f '{{.Size}}' roadlux:scratch) bytes"
# The HEALTHCHECK's first probe runs one interval (30 s) after the start.
health=starting
for _ in $(seq 45); do
    health=$(docker inspect -f '{{if .State.Health}}{{.State.Health.Status}}{{else}}none{{end}}' roadlux-demo)
    [ "$health" = starting ] || break
    sleep 1
done
echo "== health (HEALTHCHECK CMD /roadlux healthcheck): $health"
[ "$health" = healthy ]
echo "== logs (JSON):"
# sed reads to the end: with `head` and pipefail, docker logs could die of SIGPIPE (exit 141)
# whenever the container has written more lines than are shown
docker logs roadlux-demo 2>&1 | sed -n '1,5p'
