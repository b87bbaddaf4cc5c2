#!/usr/bin/env bash
# End to end: the remote `dlcc` commands against a real dlccd on port 0 — submit --wait, status,
# watch, jobs, result, download, cancel, the sweep and schedule commands — with the documented
# exit codes for an invalid job (2), an unknown id (3), a conflict (4), a bad token (5) and a
# cancelled job (6). Usage: remote_test.sh DLCC DLCCD SOURCE_DIR
set -uo pipefail
dlcc=$1; dlccd=$2; root=$3
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done; rm -rf "$work"; }
trap cleanup EXIT
passed=0; failed=0
check() {  # check NAME EXPECTED_EXIT COMMAND...
  local name=$1 expected=$2; shift 2
  "$@" > "$work/out" 2> "$work/err"; local code=$?
  if [ "$code" -eq "$expected" ]; then passed=$((passed+1)); else
    failed=$((failed+1)); echo "FAIL $name: exit $code, expected $expected"; cat "$work/out" "$work/err" | head -20; fi
}
contains() {  # contains NAME FILE TEXT
  if grep -qF -- "$3" "$2"; then passed=$((passed+1)); else failed=$((failed+1)); echo "FAIL $1: no '$3' in:"; head -20 "$2"; fi
}
start() {  # start DIR EXTRA...: starts dlccd, sets port
  local dir=$1; shift
  "$dlccd" --data-dir "$dir/data" --listen 127.0.0.1:0 --port-file "$dir/port" --log-file "$dir/log" "$@" &
  pids+=($!)
  for _ in $(seq 200); do [ -s "$dir/port" ] && break; sleep 0.05; done
  port=$(cat "$dir/port")
}

mkdir -p "$work/a"; start "$work/a" --workers 2
export DLCC_URL="http://127.0.0.1:$port"
quick="$work/quick.json"
node -e 'const j=JSON.parse(require("fs").readFileSync(process.argv[1]));j.given_path={samples:101};j.solver={enabled:false};console.log(JSON.stringify(j))' \
  "$root/schemas/examples/valid/arm2-line.json" > "$quick"

check "submit --wait" 0 "$dlcc" submit "$root/schemas/examples/valid/arm2-line.json" --wait
contains "submit --wait shows the outcome" "$work/out" "succeeded"
contains "submit --wait shows the refined DLCC" "$work/out" "refined 4.7007 kg"
id=$(head -1 "$work/out")
# Progress goes to stderr: stdout is the id, then the final status (no line per progress event).
contains "submit --wait: progress on stderr" "$work/err" "given_path"
if grep -q "defect" "$work/out"; then failed=$((failed+1)); echo "FAIL submit --wait: progress lines on stdout"; head -5 "$work/out"
else passed=$((passed+1)); fi
check "status" 0 "$dlcc" status "$id"
contains "status headline" "$work/out" "headline 4.7007 kg, refined optimal trajectory (verified in continuous time)"
contains "status puts the path first" "$work/out" "On your path: 3.1442 kg (limited by torque_speed lower joint2"
contains "status says where the time went" "$work/out" "  time: given path "
contains "status names the refinement's time" "$work/out" ", refinement "
contains "status gives the total" "$work/out" " s in all)"
check "status --json" 0 "$dlcc" status "$id" --json
contains "status --json" "$work/out" "\"status\": \"succeeded\""
check "watch a finished job" 0 "$dlcc" watch "$id"
check "jobs" 0 "$dlcc" jobs
contains "jobs table" "$work/out" "$id"
contains "jobs table headline" "$work/out" "4.7007"
check "result -o" 0 "$dlcc" result "$id" -o "$work/result.json"
node -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1]));if(!(r.refined.dlcc_kg>4.7 && r.refined.dlcc_kg<4.71))process.exit(1)' "$work/result.json" \
  && passed=$((passed+1)) || { failed=$((failed+1)); echo "FAIL result -o content"; }
check "download" 0 "$dlcc" download "$id" -o "$work/job.tar.gz"
tar -tzf "$work/job.tar.gz" > "$work/list" && grep -q "/result.json" "$work/list" && passed=$((passed+1)) || { failed=$((failed+1)); echo "FAIL archive"; }
check "cancel a finished job is a conflict" 4 "$dlcc" cancel "$id"
check "unknown id" 3 "$dlcc" status j0000
echo '{"schema":"dlcc.job/1","robot":{"preset":"arm2"}}' > "$work/bad.json"
check "invalid job" 2 "$dlcc" submit "$work/bad.json"
contains "invalid job names the pointer" "$work/err" "/task: is required (required)"
check "missing file" 2 "$dlcc" submit "$work/none.json"
check "idempotent submit" 0 "$dlcc" submit "$quick" --idempotency-key k1
first=$(cat "$work/out")
check "idempotent resubmit" 0 "$dlcc" submit "$quick" --idempotency-key k1
contains "the same job comes back" "$work/out" "$first"

# A long job cancelled while watched: exit 6.
node -e 'const j=JSON.parse(require("fs").readFileSync(process.argv[1]));j.discretization={set_points:400};console.log(JSON.stringify(j))' \
  "$root/schemas/examples/valid/biped10-line.json" > "$work/long.json"
check "submit long" 0 "$dlcc" submit "$work/long.json"
long=$(cat "$work/out")
# While it runs, status shows its phase and each start's iteration.
for _ in $(seq 300); do
  "$dlcc" status "$long" > "$work/out" 2> "$work/err" || true
  grep -q "starts at iteration" "$work/out" && break
  sleep 0.1
done
contains "status of a running job" "$work/out" "  running: "
contains "status of a running job shows the starts" "$work/out" "; starts at iteration"

( sleep 1; "$dlcc" cancel "$long" > /dev/null ) &
check "watch ends cancelled" 6 "$dlcc" watch "$long"
contains "watch shows starts (on stderr)" "$work/err" "given_path"
contains "watch ends with the status" "$work/out" "cancelled"

# Sweeps.
node -e 'const s=JSON.parse(require("fs").readFileSync(process.argv[1]));s.parameters=[{pointer:"/task/duration_s",values:[0.9,1.1]}];s.template.solver={enabled:false};console.log(JSON.stringify(s))' \
  "$root/schemas/examples/sweeps/planar-chain-grid.json" > "$work/sweep.json"
check "sweep submit --wait" 0 "$dlcc" sweep submit "$work/sweep.json" --wait
sweep=$(head -1 "$work/out")
check "sweep status" 0 "$dlcc" sweep status "$sweep"
contains "sweep status" "$work/out" "succeeded"
check "sweep summary --csv" 0 "$dlcc" sweep summary "$sweep" --csv
contains "sweep summary header" "$work/out" "job_index,job_id,/task/duration_s,status"
check "sweep summary" 0 "$dlcc" sweep summary "$sweep"
contains "sweep summary is a table" "$work/out" "#  JOB"
contains "sweep summary has the swept value" "$work/out" "/task/duration_s"
contains "sweep summary has a row per job" "$work/out" "succeeded  1.1"
check "sweep summary --json" 0 "$dlcc" sweep summary "$sweep" --json
contains "sweep summary --json" "$work/out" "\"rows\""
check "sweep download" 0 "$dlcc" sweep download "$sweep" -o "$work/sweep.tar.gz"
check "jobs of the sweep" 0 "$dlcc" jobs --sweep "$sweep"
contains "jobs of the sweep" "$work/out" "#1"

# Schedules.
node -e 'const j=JSON.parse(require("fs").readFileSync(process.argv[1]));console.log(JSON.stringify({schema:"dlcc.schedule/1",name:"nightly quick",cron:"0 2 * * *",time_zone:"Europe/Berlin",job:j}))' \
  "$quick" > "$work/schedule.json"
check "schedule add" 0 "$dlcc" schedule add "$work/schedule.json"
schedule=$(cat "$work/out")
check "schedule list" 0 "$dlcc" schedule list
contains "schedule list" "$work/out" "Europe/Berlin"
check "schedule pause" 0 "$dlcc" schedule pause "$schedule"
contains "schedule pause" "$work/out" "paused"
check "schedule resume" 0 "$dlcc" schedule resume "$schedule"
contains "schedule resume" "$work/out" "resumed; next"
check "schedule runs, none yet" 0 "$dlcc" schedule runs "$schedule"
contains "schedule runs says there are none" "$work/out" "no runs yet (next: "
check "schedule trend, none yet" 0 "$dlcc" schedule trend "$schedule"
contains "schedule trend says there are none" "$work/out" "no runs yet"
check "schedule trigger" 0 "$dlcc" schedule trigger "$schedule"
contains "schedule trigger" "$work/out" "started"
check "schedule runs" 0 "$dlcc" schedule runs "$schedule"
contains "schedule runs" "$work/out" "manual"
contains "schedule runs has a status column" "$work/out" "STATUS"
check "schedule trend" 0 "$dlcc" schedule trend "$schedule"
contains "schedule trend has the headline columns" "$work/out" "MEAN kg"
contains "schedule trend lists the manual run" "$work/out" "manual"
check "schedule rm" 0 "$dlcc" schedule rm "$schedule"
check "schedule rm again" 3 "$dlcc" schedule rm "$schedule"
echo '{"schema":"dlcc.schedule/1","cron":"0 24 * * *","time_zone":"UTC","job":{}}' > "$work/bad-schedule.json"
check "bad schedule" 2 "$dlcc" schedule add "$work/bad-schedule.json"
contains "bad schedule names the cron field" "$work/err" "/cron: hour field: 24 out of range 0-23"

# Tokens: from the config file, and a wrong one.
mkdir -p "$work/b"
printf '[[auth.tokens]]\nname = "ci"\ntoken = "ci-token-0123456789abcdef"\nrole = "submit"\n' > "$work/b/dlccd.toml"
start "$work/b" --config "$work/b/dlccd.toml" --workers 1
check "no token" 5 "$dlcc" --url "http://127.0.0.1:$port" jobs
printf 'url = "http://127.0.0.1:%s"\ntoken = "ci-token-0123456789abcdef"\n' "$port" > "$work/client.toml"
unset DLCC_URL
check "token from the config file" 0 env DLCC_CONFIG="$work/client.toml" "$dlcc" submit "$quick" --wait
check "unreachable server" 1 "$dlcc" --url http://127.0.0.1:1 jobs

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
