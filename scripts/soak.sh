#!/bin/sh
# Soak: 60 s of mixed traffic at about twice saturation against a fresh `roadlux serve`
# (README "Soak"). Mixed traffic = synchronous evaluations, evaluation jobs (some cancelled),
# hostile requests (oversized and malformed bodies, absurd counts, wrong media types, bad
# ids), and slow clients holding half-sent requests. Saturation is measured first: the
# evaluations per second that `cores` closed-loop clients get; the soak then offers twice that
# rate of evaluations plus the other traffic.
# Reports: crash or not, RSS peak (VmHWM), answers by status, and whether every accepted job
# ended. Exit 0 only when the server is alive, no answer was a 5xx other than the documented
# 503 (busy), and every accepted job ended.
# Usage: scripts/soak.sh [BIN]   (default target/release/roadlux; build it first:
#        cargo build --release). SOAK_SECONDS (60), SOAK_SLOW (200 slow clients).
# Not in CI: it needs a release build and a minute of both cores.
set -eu
cd "$(dirname "$0")/.."
BIN="${1:-target/release/roadlux}"
[ -x "$BIN" ] || { echo "soak.sh: no binary at $BIN (cargo build --release)" >&2; exit 2; }
OUT="${TMPDIR:-/tmp}/roadlux-soak.$$"
mkdir -p "$OUT"
ROADLUX_STORE=memory "$BIN" serve --addr 127.0.0.1:0 >"$OUT/server.out" 2>"$OUT/server.log" &
PID=$!
trap 'kill "$PID" 2>/dev/null || true' EXIT
URL=""
i=0
while [ $i -lt 100 ] && [ -z "$URL" ]; do
  URL="$(sed -n 's/^roadlux listening on \(http:[^ ]*\)$/\1/p' "$OUT/server.out")"
  [ -n "$URL" ] || sleep 0.1
  i=$((i + 1))
done
[ -n "$URL" ] || { echo "soak.sh: the server did not start" >&2; cat "$OUT/server.log" >&2; exit 2; }
python3 - "$URL" "$PID" "${SOAK_SECONDS:-60}" "${SOAK_SLOW:-200}" <<'EOF'
import collections, http.client, json, os, socket, sys, threading, time, urllib.parse

url, pid, seconds, n_slow = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
u = urllib.parse.urlparse(url)
HOST, PORT = u.hostname, u.port
example = open("examples/two-lane-m-class.json", "rb").read()
scheme = json.loads(example)
heavy = dict(scheme, rules={"n": 400, "points_per_lane": 20}, include_grids=False)
heavy = json.dumps(heavy).encode()
absurd = json.dumps(dict(scheme, rules={"ti": {"positions": 10**15}})).encode()
statuses = collections.Counter()
lock = threading.Lock()
jobs = []
stop = threading.Event()


def request(method, path, body=None, ctype="application/json", timeout=30):
    c = http.client.HTTPConnection(HOST, PORT, timeout=timeout)
    try:
        h = {"Host": "127.0.0.1"}
        if body is not None:
            h["Content-Type"] = ctype
        c.request(method, path, body=body, headers=h)
        r = c.getresponse()
        data = r.read()
        return r.status, data
    except Exception as e:  # a reset or a timeout is counted, never hidden
        return type(e).__name__, b""
    finally:
        c.close()


def count(kind, status):
    with lock:
        statuses[(kind, status)] += 1


def rss_kib():
    try:
        d = dict(l.split(":", 1) for l in open(f"/proc/{pid}/status"))
        return int(d["VmRSS"].split()[0]), int(d["VmHWM"].split()[0])
    except Exception:
        return None, None


# --- saturation: evaluations/s with one closed-loop client per core ---
cores = os.cpu_count() or 2
done = [0]
t_end = time.time() + 5


def closed_loop():
    while time.time() < t_end:
        s, _ = request("POST", "/v1/evaluate", example)
        if s == 200:
            with lock:
                done[0] += 1


ts = [threading.Thread(target=closed_loop) for _ in range(cores)]
[t.start() for t in ts]
[t.join() for t in ts]
saturation = done[0] / 5.0
rate = 2.0 * saturation
print(f"soak: saturation {saturation:.1f} evaluations/s with {cores} clients; offering {rate:.1f}/s for {seconds:.0f} s")

t0 = time.time()
deadline = t0 + seconds


def paced(kind, per_s, fn):
    """Sends fn() about per_s times a second, from as many threads as needed (open loop)."""
    def worker(offset, n):
        k = 0
        while not stop.is_set():
            due = t0 + (k * n + offset) / per_s
            k += 1
            if due > deadline:
                return
            wait = due - time.time()
            if wait > 0:
                time.sleep(wait)
            count(kind, fn())
    n = 32
    return [threading.Thread(target=worker, args=(i, n), daemon=True) for i in range(n)]


def evaluate():
    return request("POST", "/v1/evaluate", example)[0]


def submit_job():
    s, b = request("POST", "/v1/jobs", heavy)
    if s == 202:
        jid = json.loads(b)["id"]
        with lock:
            jobs.append(jid)
            cancel = len(jobs) % 3 == 0
        if cancel:
            count("cancel", request("DELETE", f"/v1/jobs/{jid}")[0])
    return s


hostile_cases = [
    ("POST", "/v1/evaluate", b"x" * (5 * 1024 * 1024), "application/json"),
    ("POST", "/v1/evaluate", b"{\"rows\": [", "application/json"),
    ("POST", "/v1/evaluate", absurd, "application/json"),
    ("POST", "/v1/jobs", absurd, "application/json"),
    ("POST", "/v1/evaluate", example, "text/plain"),
    ("GET", "/v1/jobs/not-a-uuid", None, None),
    ("POST", "/v1/photometry", b"IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 60\n0 90\n0\n1e308 1e308\n", "text/plain"),
]
hi = [0]


def hostile():
    with lock:
        case = hostile_cases[hi[0] % len(hostile_cases)]
        hi[0] += 1
    m, p, b, ct = case
    return request(m, p, b, ct or "application/json")[0]


def slow_clients():
    """Keeps n_slow connections holding half-sent requests, reopening those the server closes."""
    socks = []
    while not stop.is_set() and time.time() < deadline:
        socks = [s for s in socks if s.fileno() != -1]
        while len(socks) < n_slow:
            try:
                s = socket.create_connection((HOST, PORT), timeout=5)
                s.sendall(b"POST /v1/evaluate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Le")
                s.setblocking(False)
                socks.append(s)
            except OSError:
                count("slow", "connect-failed")
                break
        for s in socks:
            try:
                if s.recv(1) == b"":
                    s.close()
                    count("slow", "closed-by-server")
            except BlockingIOError:
                pass
            except OSError:
                s.close()
                count("slow", "reset")
        time.sleep(0.5)
    for s in socks:
        s.close()


peak = [0]


def sample():
    while not stop.is_set():
        r, _ = rss_kib()
        if r:
            peak[0] = max(peak[0], r)
        time.sleep(0.1)


threads = paced("evaluate", rate, evaluate)
threads += paced("job", 2.0, submit_job)
threads += paced("hostile", 10.0, hostile)
threads += [threading.Thread(target=slow_clients, daemon=True), threading.Thread(target=sample, daemon=True)]
[t.start() for t in threads]
while time.time() < deadline:
    time.sleep(1)
stop.set()
time.sleep(1)

# --- every accepted job must end ---
ended = collections.Counter()
t_wait = time.time() + 180
pending = list(jobs)
while pending and time.time() < t_wait:
    left = []
    for jid in pending:
        s, b = request("GET", f"/v1/jobs/{jid}")
        st = json.loads(b).get("status") if s == 200 else str(s)
        if st in ("queued", "running"):
            left.append(jid)
        else:
            ended[st] += 1
    pending = left
    if pending:
        time.sleep(0.5)
alive = request("GET", "/healthz")[0] == 200
rss, hwm = rss_kib()
elapsed = time.time() - t0
by_kind = collections.defaultdict(dict)
for (k, s), n in sorted(statuses.items(), key=lambda x: (x[0][0], str(x[0][1]))):
    by_kind[k][str(s)] = n
bad = {k: v for k, v in statuses.items() if isinstance(k[1], int) and k[1] >= 500 and k[1] != 503}
resets = {k: v for k, v in statuses.items() if isinstance(k[1], str) and k[0] != "slow"}
report = {
    "cores": cores,
    "saturation_evaluations_per_s": round(saturation, 1),
    "offered_evaluations_per_s": round(rate, 1),
    "evaluations_ok_per_s": round(statuses[("evaluate", 200)] / seconds, 1),
    "answers": by_kind,
    "jobs_accepted": len(jobs),
    "jobs_ended": dict(ended),
    "jobs_not_ended": len(pending),
    "rss_peak_mib": round((hwm or peak[0]) / 1024, 1),
    "rss_end_mib": round((rss or 0) / 1024, 1),
    "alive": alive,
    "server_errors": {f"{k[0]} {k[1]}": v for k, v in bad.items()},
    "client_errors": {f"{k[0]} {k[1]}": v for k, v in resets.items()},
}
print(json.dumps(report, indent=2))
ok = alive and not pending and not bad
print("soak: PASS" if ok else "soak: FAIL")
sys.exit(0 if ok else 1)
EOF
