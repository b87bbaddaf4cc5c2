#!/usr/bin/env bash
# The main job on embedded defaults: install what is missing, build, print the paper's table
# (deploy/paper_table.sh: both tasks on biped10 and the 2-link arm, DLCC I, torque-only, DLCC II,
# refined), then run the job server dlccd in the foreground on 127.0.0.1:8080 (DLCC_PORT to
# change) with its SQLite store in dlcc-data/. The shipped examples, the paper's tasks among
# them, are served by GET /v1/examples, ready to submit. Ctrl-C stops it cleanly; a restart on
# the same folder finds every job again.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup-debian.sh"
"$root/deploy/build.sh" > /dev/null
"$root/deploy/paper_table.sh"
port=${DLCC_PORT:-8080}
url="http://127.0.0.1:$port"
cat <<TEXT

dlccd is starting on $url (data in $root/dlcc-data). Try, from another terminal:
  curl -s $url/v1/examples
  curl -s -H 'Content-Type: application/json' --data @schemas/examples/valid/biped10-line.json $url/v1/jobs
  curl -s $url/v1/jobs                          # newest first; then /v1/jobs/ID, /events, /result, /archive
TEXT
exec "$root/build/server/dlccd" --data-dir "$root/dlcc-data" --listen "127.0.0.1:$port"
