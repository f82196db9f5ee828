-- wrk script of scripts/loadtest.sh (ROADLUX_LOADGEN=wrk): POSTs the JSON file named after
-- `--` on every connection, and prints one summary line that the shell script reads:
--   loadtest-wrk: answers=N status_ge_400=N socket_errors=N requests_per_s=R p50_ms=A p99_ms=B

function init(args)
   local path = args[1] or "examples/two-lane-m-class.json"
   local f = assert(io.open(path, "rb"))
   wrk.body = f:read("*a")
   f:close()
   wrk.method = "POST"
   wrk.headers["Content-Type"] = "application/json"
end

function done(summary, latency, requests)
   local e = summary.errors
   io.write(string.format(
      "loadtest-wrk: answers=%d status_ge_400=%d socket_errors=%d requests_per_s=%.0f p50_ms=%.2f p99_ms=%.2f\n",
      summary.requests, e.status, e.connect + e.read + e.write + e.timeout,
      summary.requests / (summary.duration / 1e6),
      latency:percentile(50) / 1000, latency:percentile(99) / 1000))
end
