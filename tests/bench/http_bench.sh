#!/usr/bin/env bash
# Load test of dlccd on loopback with wrk (docs/PERFORMANCE.md): POST /v1/jobs while the
# workers are busy, GET /v1/jobs/{id}, and resident memory once 10,000 jobs are stored.
# Usage: tests/bench/http_bench.sh [BUILD_DIR]   (needs wrk: apt-get install wrk)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
work=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT

"$build/server/dlccd" --data-dir "$work/data" --listen 127.0.0.1:0 --port-file "$work/port" \
  --workers 2 --max-queued 10000000 --log-level warn --log-file "$work/dlccd.log" &
pid=$!
for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
url="http://127.0.0.1:$(cat "$work/port")"

# Keep both workers busy: two long biped10 jobs (400 set points).
python3 - "$root" > "$work/long.json" <<'PY'
import json, sys
job = json.load(open(sys.argv[1] + "/schemas/examples/valid/biped10-line.json"))
job["discretization"] = {"set_points": 400}
print(json.dumps(job))
PY
for _ in 1 2; do
  curl -sf -o /dev/null -H 'Content-Type: application/json' --data-binary @"$work/long.json" "$url/v1/jobs"
done
sleep 1
echo "busy workers: $(curl -s "$url/metrics" | awk '/^dlcc_workers_busy /{print $2}')"

cat > "$work/post.lua" <<LUA
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = io.open("$root/schemas/examples/valid/arm2-line.json"):read("*a")
LUA
echo "== POST /v1/jobs (arm2-line), 4 connections, 10 s"
wrk -t2 -c4 -d10s --latency -s "$work/post.lua" "$url/v1/jobs" | grep -E "Requests/sec|Latency|50%|90%|99%|Non-2xx|Socket"

id=$(curl -s "$url/v1/jobs?limit=1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["jobs"][0]["id"])')
echo "== GET /v1/jobs/$id, 8 connections, 10 s"
wrk -t2 -c8 -d10s --latency "$url/v1/jobs/$id" | grep -E "Requests/sec|Latency|50%|90%|99%|Non-2xx|Socket"

stored=$(curl -s "$url/metrics" | awk -F' ' '/^dlcc_jobs\{/{s+=$2} END{print s}')
echo "== stored jobs: $stored"
echo "resident memory: $(awk '/VmRSS/{print $2, $3}' /proc/$pid/status) (peak $(awk '/VmHWM/{print $2, $3}' /proc/$pid/status))"
