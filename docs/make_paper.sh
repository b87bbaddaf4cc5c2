#!/usr/bin/env bash
# Solves the paper's two tasks (schemas/examples/valid/biped10-line.json and biped10-circle.json),
# standing and walking (biped10-line-walking.json, biped10-circle-walking.json), and writes
# docs/PAPER.md: the paper's numbers beside ours, and why they differ.
#
#   docs/make_paper.sh [DLCC_BINARY]     # default: build/clients/cli/dlcc under the repo root
#
# Needs the built dlcc binary and node (no npm packages). Writes only docs/PAPER.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dlcc=${1:-"$root/build/clients/cli/dlcc"}
if [[ ! -x $dlcc ]]; then
  echo "make_paper.sh: no dlcc binary at $dlcc (build it, or pass its path)" >&2
  exit 1
fi
command -v node > /dev/null || { echo "make_paper.sh: node is required" >&2; exit 1; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for task in biped10-line biped10-circle biped10-line-walking biped10-circle-walking; do
  # --no-series keeps stdout short; the result.json that --out writes has every series.
  "$dlcc" solve "$root/schemas/examples/valid/$task.json" --no-series --out "$tmp/$task" > /dev/null
done

commit=$(git -C "$root" describe --always --dirty 2> /dev/null || echo unknown)
date=$(date -u '+%Y-%m-%d %H:%M UTC')

jobs="$root/schemas/examples/valid"
node - "$tmp/biped10-line/result.json" "$tmp/biped10-circle/result.json" "$jobs/biped10-line.json" \
  "$jobs/biped10-circle.json" "$root/docs/PAPER.md" "$date" "$commit" \
  "$tmp/biped10-line-walking/result.json" "$tmp/biped10-circle-walking/result.json" \
  "$jobs/biped10-line-walking.json" "$jobs/biped10-circle-walking.json" << 'EOF'
"use strict";
const fs = require("fs");
const [lineFile, circleFile, lineJobFile, circleJobFile, outFile, date, commit,
       walkLineFile, walkCircleFile, walkLineJobFile, walkCircleJobFile] = process.argv.slice(2);
const read = (file) => JSON.parse(fs.readFileSync(file, "utf8"));
const line = read(lineFile), circle = read(circleFile);
const lineJob = read(lineJobFile), circleJob = read(circleJobFile);
const walkLine = read(walkLineFile), walkCircle = read(walkCircleFile);
const walkLineJob = read(walkLineJobFile), walkCircleJob = read(walkCircleJobFile);

// Four significant digits; "-" for a missing value.
const sig = (x) => {
  if (x === null || x === undefined || !Number.isFinite(x)) return "-";
  if (x === 0) return "0";
  const a = Math.abs(x);
  return a >= 1e-3 && a < 1e6 ? x.toPrecision(4) : x.toExponential(3);
};
const pct = (x) => (x === null || x === undefined || !Number.isFinite(x) ? "-" : (x >= 0 ? "+" : "") + sig(x) + "%");

// What each result says, with the quantities the table and the sentences need.
// Constraints closer than this to their bound count as active (N m, m, rad/s^3).
const kActive = 1e-6;

function facts(r, job) {
  const g = r.given_path, o = r.optimal || {}, t = o.trajectory;
  const c = job.constraints || {};
  const jerk = c.jerk_max_rad_s3;
  const f = {
    dlcc1: g.dlcc_kg, torqueOnly: g.torque_only_dlcc_kg, limitedBy: g.limited_by,
    dlcc2: o.dlcc_kg ?? null, status: o.status ?? "not computed", iterations: o.iterations ?? null,
    bestStart: o.best_start ?? null, gain: r.summary ? r.summary.gain_percent : null,
    verdict: o.agreement ? o.agreement.verdict : "The optimal trajectory was not computed.",
    setPoints: o.set_points ?? null, peakTau: null, tauMargin: null, zmpMargin: null, zmpUpper: null,
    stoppedBy: null, warm: null, cold: null, timeLaw: job.task.time_law, jerk: jerk ?? null,
    intervals: 0, zmpActive: 0, tauActive: 0, tauActiveMinSpeed: null, jerkActive: 0,
  };
  if (o.starts && o.best_start) {
    const best = o.starts.find((s) => s.label === o.best_start);
    if (best) f.stoppedBy = best.stopped_by;
  }
  if (t) {
    // The peak torque and which constraints the optimum rides: an interval counts once per kind.
    f.intervals = t.tau_Nm.length;
    let peak = 0;
    t.tau_Nm.forEach((row, j) => {
      let active = false;
      row.forEach((tau, i) => {
        peak = Math.max(peak, Math.abs(tau));
        if (Math.min(t.tau_upper_Nm[j][i] - tau, tau - t.tau_lower_Nm[j][i]) <= kActive) {
          active = true;
          const speed = Math.abs(t.qd_rad_s[j][i]);
          f.tauActiveMinSpeed = f.tauActiveMinSpeed === null ? speed : Math.min(f.tauActiveMinSpeed, speed);
        }
      });
      if (active) f.tauActive++;
    });
    f.peakTau = peak;
    if (t.zmp_x_m) {
      // null: the ground would have to pull there (no ZMP on the ground), which is not "active".
      // Each node's own bounds (a support schedule moves them), else the stance foot's.
      const lower = (j) => (t.zmp_lower_by_node_m ? t.zmp_lower_by_node_m[j] : t.zmp_lower_m);
      const upper = (j) => (t.zmp_upper_by_node_m ? t.zmp_upper_by_node_m[j] : t.zmp_upper_m);
      f.zmpActive = t.zmp_x_m.filter((x, j) => x !== null && Math.min(upper(j) - x, x - lower(j)) <= kActive).length;
    }
    if (jerk !== undefined) {
      const limit = (i) => (Array.isArray(jerk) ? jerk[i] : jerk);
      f.jerkActive = t.qddd_rad_s3.filter((row) => row.some((x, i) => limit(i) - Math.abs(x) <= kActive)).length;
    }
  }
  f.explanation = g.explanation;
  f.refinedStatus = r.refined ? r.refined.status : null;
  f.refined = r.refined ? r.refined.dlcc_kg : null;
  f.refinedError = r.refined ? r.refined.final_state_error : null;
  // Against the Euler optimum, %; and the refined optimum's worst kind on the dense output.
  f.refinedChange = r.refined && o.dlcc_kg ? (100 * (r.refined.dlcc_kg - o.dlcc_kg)) / o.dlcc_kg : null;
  f.refinedWorst = r.refined && r.refined.verification ? r.refined.verification.where : null;
  f.eulerError = o.verification ? o.verification.final_state_error : null;
  const ipopt = r.crosscheck && r.crosscheck.ipopt;
  if (ipopt) {
    f.warm = ipopt;
    f.cold = ipopt.cold;
  }
  return f;
}
const L = facts(line, lineJob), C = facts(circle, circleJob);
const WL = facts(walkLine, walkLineJob), WC = facts(walkCircle, walkCircleJob);

// Each row: the quantity, then the paper's line, ours standing and walking, and the same for the circle.
const row = (name, paperLine, paperCircle, value) =>
  [name, paperLine, value(L), value(WL), paperCircle, value(C), value(WC)];
const rows = [
  row("DLCC I (all constraints), kg", "0.837", "0.51", (f) => sig(f.dlcc1)),
  row("torque-only DLCC I, kg", "1.233", "0.814", (f) => sig(f.torqueOnly)),
  row("DLCC II (optimal), kg", "1.52", "0.901", (f) => sig(f.dlcc2)),
  row("ILP iterations (best start)", "10", "8", (f) => f.iterations ?? "-"),
  row("gain DLCC II over DLCC I, %", "+82%", "+78%", (f) => pct(f.gain)),
  row("peak optimal torque max abs(tau), N m", "17.5", "16.88", (f) => sig(f.peakTau)),
  row("Euler optimum on the continuous robot: final-state error", "-", "-", (f) => sig(f.eulerError)),
  row("refined DLCC II (continuous model), kg", "-", "-", (f) => sig(f.refined)),
  row("refined optimum: final-state error", "-", "-", (f) => sig(f.refinedError)),
  row("Ipopt cross-check (warm), relative difference", "-", "-", (f) => (f.warm ? sig(f.warm.relative_difference) : "-")),
  row("Ipopt cold, relative difference", "-", "-", (f) => (f.cold ? sig(f.cold.relative_difference) : "-")),
];

const both = (a, b, unit = "") => `${a} / ${b}${unit}`;
const where = (lb) => `the ${lb.side} ${lb.constraint} bound${lb.joint ? " of " + lb.joint : ""} at t = ${lb.time_s.toFixed(3)} s`;
// The active set of an optimum in words.
const activeOf = (f) => {
  const parts = [`ZMP bounds on ${f.zmpActive}/${f.intervals} intervals`];
  if (f.jerk !== null) parts.push(`jerk limit on ${f.jerkActive}/${Math.max(f.intervals - 1, 0)}`);
  parts.push(f.tauActive === 0 ? "no torque-speed line" :
    `torque-speed line on ${f.tauActive}/${f.intervals}, all at |q'| >= ${sig(f.tauActiveMinSpeed)} rad/s`);
  return parts.join(", ");
};
const coldText = (f) => !f.cold ? "not run" :
  `${f.cold.status} after ${f.cold.iterations} iterations, relative difference ${sig(f.cold.relative_difference)}`;

const sentences = [
  `**DLCC I** (${both(sig(L.dlcc1), sig(C.dlcc1), " kg")} against ${both("0.837", "0.51", " kg")}): our tasks are ` +
  "the paper's coordinates scaled by 0.3 about the right shoulder, because the paper's line is 1.01 m long " +
  "while the arm reaches 0.49 m, and on them our robot, a 2.46 kg biped whose ZMP must stay on a 0.122 m " +
  `foot, is limited by ${where(L.limitedBy)} (line) and ${where(C.limitedBy)} (circle).`,
  `**Torque-only DLCC I** (${both(sig(L.torqueOnly), sig(C.torqueOnly), " kg")} against ${both("1.233", "0.814", " kg")}): ` +
  "the scaled tasks keep the payload within 0.424 m of the shoulder instead of up to 1.41 m, so its lever " +
  "arm is about a third of the paper's, while Table 1's inertias, used as printed (0.054 kg m^2 per arm " +
  "link, about 80 times a uniform rod's), keep the arm's own inertial torques large in both.",
  `**DLCC II** (${both(sig(L.dlcc2), sig(C.dlcc2), " kg")} against ${both("1.52", "0.901", " kg")}): besides the ` +
  `scaled geometry and the small foot, the paper does not state its time law (we use ${L.timeLaw}), its jerk ` +
  `limit (we use ${L.jerk ?? "none"} rad/s^3) or its number of set points (we use ${L.setPoints ?? "-"}), and the paper's robot walks ` +
  "during the task with a gait it does not give: ours stands still in the standing columns and walks two steps of our own " +
  "gait in the walking columns (below).",
  `**ILP iterations** (${both(L.iterations ?? "-", C.iterations ?? "-")} against ${both("10", "8")}): ours is the ` +
  "full-space (sparse) LP with a trust region and a filter-like step acceptance (METHOD.md section 5), " +
  `stopped by the test "${L.stoppedBy ?? "-"}" / "${C.stoppedBy ?? "-"}" on a different problem, so the counts ` +
  "are not comparable.",
  `**Gain** (${both(pct(L.gain), pct(C.gain))} against ${both("+82%", "+78%")}): our DLCC I is set by the ` +
  `${L.limitedBy.constraint === C.limitedBy.constraint ? L.limitedBy.constraint : both(L.limitedBy.constraint, C.limitedBy.constraint)} bound on ` +
  `a ${L.timeLaw} time law${L.timeLaw === "cubic" ? ", which accelerates at its full rate at both ends," : ""} and the optimal trajectory is free ` +
  "to shape those accelerations, so the ratio measures our time law and our standing robot's foot more than " +
  "the paper's walking robot.",
  `**Peak optimal torque** (${both(sig(L.peakTau), sig(C.peakTau), " N m")} against ${both("17.5", "16.88", " N m")}): ` +
  `the active constraints of our optimum are (line) ${activeOf(L)}; (circle) ${activeOf(C)}; the torque-speed lines bind only near ` +
  "the 2.5 rad/s no-load speed, where they leave little torque, so the peak stays far below the 17 N m stall " +
  "torque of the arm motors, which the paper's peaks reach.",
  "**Ipopt cross-check** (the paper has none): Ipopt solving the same discrete problem, warm-started from " +
  `the ILP optimum, ends ${L.warm ? L.warm.status : "-"} / ${C.warm ? C.warm.status : "-"}; started cold from the ` +
  `first start it ends ${coldText(L)} (line) and ${coldText(C)} (circle).`,
  "**Continuous time** (the paper has none): the Euler optimum's torques, held over each interval and " +
  `applied to the continuous robot (SUNDIALS CVODES), miss the target state by ${both(sig(L.eulerError), sig(C.eulerError))} ` +
  "(rad and rad/s). The same ILP on the continuous model (CVODES transitions with forward sensitivities), " +
  `warm-started from the Euler optimum, carries ${both(sig(L.refined), sig(C.refined), " kg")} and misses by ` +
  `${both(sig(L.refinedError), sig(C.refinedError))}, ${both(pct(L.refinedChange), pct(C.refinedChange))} against the ` +
  "Euler optimum; its constraints hold at the nodes and at check points inside every interval, and on the " +
  `verifier's dense output its closest constraint is ${worstText(L.refinedWorst)} (line) and ` +
  `${worstText(C.refinedWorst)} (circle): that is the number the robot bears out.`,
];

// "zmp upper at t = 0.150 s (3.65e-13 m)" from a verification's `where`.
function worstText(w) {
  if (!w) return "-";
  const unit = { torque_speed: "N m", joint_limits: "rad", zmp: "m", jerk: "rad/s^3" }[w.constraint] ?? "";
  const joint = w.joint ? ` ${w.joint}` : "";
  return `${w.constraint} ${w.side}${joint} at t = ${w.time_s.toFixed(3)} s (${w.value > 0 ? "over by" : "margin"} ${sig(Math.abs(w.value))} ${unit})`;
}

const jobText = (job, r, name) => {
  const o = r.optimal || {};
  const own = job.solver || job.discretization ? "the job's own" : "the default";
  return `The ${name} job: preset \`${job.robot.preset ?? "-"}\`, ${job.task.path.type} path, ` +
    `${job.task.duration_s} s ${job.task.time_law} time law, jerk limit ${job.constraints?.jerk_max_rad_s3 ?? "none"} rad/s^3; ` +
    `${own} optimal-trajectory options (${o.set_points ?? "-"} set points, ${o.starts ? o.starts.length : 0} starts, ` +
    `${o.lp ?? "-"} LP${r.crosscheck ? ", Ipopt cross-check" : ""}).`;
};

const table = ["| quantity | paper line | dlcc line, standing | dlcc line, walking | paper circle | dlcc circle, standing | dlcc circle, walking |",
               "|---|---:|---:|---:|---:|---:|---:|"]
  .concat(rows.map((r) => `| ${r.join(" | ")} |`));

// The longest and shortest support of a schedule (robot.support_phases), m.
const spans = (r) => (r.robot?.support_phases ?? []).map((p) => p.upper_x_m - p.lower_x_m);
const longest = (r) => Math.max(...spans(r)), shortest = (r) => Math.min(...spans(r));
// The walking columns in words.
const walkingText = (f, s, name) =>
  `**${name}**: DLCC I ${sig(f.dlcc1)} kg (standing ${sig(s.dlcc1)} kg): ${f.explanation} ` +
  `DLCC II ${sig(f.dlcc2)} kg (standing ${sig(s.dlcc2)} kg): ${f.verdict} The optimum rides ${activeOf(f)}. ` +
  `Ipopt warm ends ${f.warm ? f.warm.status : "-"}, cold ${coldText(f)}. Refined on the continuous model: ` +
  `${sig(f.refined)} kg (${f.refinedStatus ?? "not run"}), final-state error ${sig(f.refinedError)}, ` +
  `closest constraint on the dense output ${worstText(f.refinedWorst)}.`;

const md = `# dlcc beside the paper

The paper is AL-Maliki & Korayem, "Trajectory optimization of biped robots with maximum load carrying
capacities: iterative linear programming approach", IJIEPR 34(3), 2023 (Table 1 and Section 5,
summarised in [\`METHOD.md\`](METHOD.md) section 10). The paper's columns are its reported numbers;
the dlcc columns are computed here on **our** model of its robot, with every assumption stated in
[\`engine/model/presets/ASSUMPTIONS.md\`](../engine/model/presets/ASSUMPTIONS.md). The paper's tasks
are not reachable by its robot as described, so we do not expect the numbers to agree, and neither
column is the other.

${table.join("\n")}

## Why the numbers differ

${sentences.map((s) => "* " + s).join("\n")}

## Walking

The walking columns solve the same tasks while the robot walks two steps: our gait (the paper gives
none), stated in [\`ASSUMPTIONS.md\`](../engine/model/presets/ASSUMPTIONS.md) under "Walking" and
generated by \`schemas/examples/generators/biped10_walk.py\`. The robot stands on both feet, then on
the left while the right foot steps 0.06 m, on both, on the right while the left foot steps, and on
both again. The support phases bound the ZMP by the feet that stand, and the arm's base moves with
the legs (METHOD.md, "A change of stance").

${[walkingText(WL, L, "Line"), walkingText(WC, C, "Circle")].map((s) => "* " + s).join("\n")}
* **Why walking can carry more than standing.** The gait is ours, and it was made to carry:
  its pelvis leans back against the arm's reach, by 0.04 m over the task, and the robot stands on
  both feet for 30% of the time, on a support ${sig(longest(walkLine))} m long instead of the one foot's ${sig(shortest(walkLine))} m.
  The standing robot does neither, and its payload is set by its ZMP at the toe. A gait that does
  not counterbalance the arm carries less: with the pelvis walking at a constant speed over each
  ankle (steps of 0.06 to 0.10 m, lifted 0.02 m, 0 to 0.03 m behind the ankles; ten gaits tried
  while choosing this one, not rerun here), the line's given path is infeasible even unloaded, its
  ZMP past the right toe early in the second step, where the swinging leg's inertia (0.0983 kg m^2
  per leg link, Table 1 as printed) moves the ZMP by about 0.04 m, and DLCC II is 0.28 to 0.60 kg.

## Agreement of the starts

* line, standing: ${L.verdict} Best start: ${L.bestStart ?? "none"} (status ${L.status}).
* line, walking: ${WL.verdict} Best start: ${WL.bestStart ?? "none"} (status ${WL.status}).
* circle, standing: ${C.verdict} Best start: ${C.bestStart ?? "none"} (status ${C.status}).
* circle, walking: ${WC.verdict} Best start: ${WC.bestStart ?? "none"} (status ${WC.status}).

## Jobs

* line: [\`schemas/examples/valid/biped10-line.json\`](../schemas/examples/valid/biped10-line.json)
* circle: [\`schemas/examples/valid/biped10-circle.json\`](../schemas/examples/valid/biped10-circle.json)
* walking: [\`schemas/examples/valid/biped10-line-walking.json\`](../schemas/examples/valid/biped10-line-walking.json), [\`biped10-circle-walking.json\`](../schemas/examples/valid/biped10-circle-walking.json)

${jobText(lineJob, line, "line")}
${jobText(circleJob, circle, "circle")}
Every key is explained in [\`JOB_FORMAT.md\`](JOB_FORMAT.md). Source: commit ${commit}.

Generated by docs/make_paper.sh on ${date}; do not edit by hand.
`;
fs.writeFileSync(outFile, md);
console.log(table.join("\n"));
EOF
echo "wrote $root/docs/PAPER.md"
