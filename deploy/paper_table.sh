#!/usr/bin/env bash
# The paper's table: solve the paper's two
# tasks (line and circle) on the biped10 preset, standing and walking two steps, and on the 2-link
# arm, printing DLCC I, the
# torque-only DLCC I, DLCC II (the optimal trajectory on the Euler grid) and DLCC II refined on the
# continuous model, beside the paper's numbers. Results land
# in out/<task>/ (result.json, given_path_series.csv, optimal_trajectory.csv, optimal_history.csv).
# Expects a build (deploy/build.sh); deploy/quickstart.sh runs it before starting dlccd.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dlcc="$root/build/clients/cli/dlcc"
out="${DLCC_PAPER_OUT:-$root/out}"  # where results land (the docs test sets it)
printf '%-22s %10s %10s %11s %11s %17s  %s\n' task "DLCC I kg" "torque kg" "DLCC II kg" "refined kg" \
  "paper I/torque/II" "DLCC I limited by"
for task in biped10-line biped10-circle biped10-line-walking biped10-circle-walking arm2-line arm2-circle; do
  "$dlcc" solve "$root/schemas/examples/valid/$task.json" --out "$out/$task" > /dev/null
  case $task in
    biped10-line*) paper="0.837/1.233/1.52";; biped10-circle*) paper="0.51/0.814/0.901";; *) paper="-";;
  esac
  node -e '
    const doc = JSON.parse(require("fs").readFileSync(process.argv[1]));
    const r = doc.given_path, l = r.limited_by;
    const f = (x) => x === null || x === undefined ? "-" : x.toFixed(4);
    const optimal = doc.optimal ? f(doc.optimal.dlcc_kg) : "-";
    const refined = doc.refined ? f(doc.refined.dlcc_kg) : "-";
    console.log(process.argv[2].padEnd(22), f(r.dlcc_kg).padStart(10), f(r.torque_only_dlcc_kg).padStart(10),
      optimal.padStart(11), refined.padStart(11), process.argv[3].padStart(17), " " + l.constraint + " " + l.side +
      (l.joint ? " " + l.joint : "") + " at t = " + l.time_s.toFixed(3) + " s");
  ' "$out/$task/result.json" "$task" "$paper"
done
echo "Results and CSV series in $out/. The paper's geometry is scaled to the arm's reach;"
echo "see engine/model/presets/ASSUMPTIONS.md for why the numbers differ (docs/PAPER.md compares them)."
