#!/usr/bin/env bash
# The main job on embedded defaults: install what is missing, build, and solve the paper's two
# tasks (line and circle) on the biped10 preset and on the 2-link arm, printing DLCC I beside the
# paper's numbers. Results land in out/<task>/ (result.json, given_path_series.csv).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup-debian.sh"
"$root/deploy/build.sh" > /dev/null
dlcc="$root/build/clients/cli/dlcc"
printf '%-16s %10s %12s %12s  %s\n' task "DLCC I kg" "torque kg" "paper kg" "limited by"
for task in biped10-line biped10-circle arm2-line arm2-circle; do
  "$dlcc" solve "$root/schemas/examples/valid/$task.json" --out "$root/out/$task" > /dev/null
  case $task in
    biped10-line) paper="0.837/1.233";; biped10-circle) paper="0.51/0.814";; *) paper="-";;
  esac
  node -e '
    const r = JSON.parse(require("fs").readFileSync(process.argv[1])).given_path;
    const l = r.limited_by;
    const f = (x) => x === null ? "-" : x.toFixed(4);
    console.log(process.argv[2].padEnd(16), f(r.dlcc_kg).padStart(10), f(r.torque_only_dlcc_kg).padStart(12),
      process.argv[3].padStart(12), " " + l.constraint + " " + l.side + (l.joint ? " " + l.joint : "") +
      " at t = " + l.time_s.toFixed(3) + " s");
  ' "$root/out/$task/result.json" "$task" "$paper"
done
echo "Results and CSV series in $root/out/. The paper's geometry is scaled to the arm's reach;"
echo "see engine/model/presets/ASSUMPTIONS.md for why the numbers differ."
