#!/usr/bin/env bash
# End to end: `dlcc solve` on every valid example (exit 0, result valid against
# result.schema.json with ajv, CSV written), on invalid examples (exit 2, problem list on
# stderr naming the declared pointer), on a missing file (exit 2) and on an output folder that
# cannot be written (exit 1).
set -euo pipefail
dlcc=$1; node=$2; root=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
passed=0; failed=0
ok() { passed=$((passed+1)); }
bad() { echo "FAIL: $*"; failed=$((failed+1)); }

results=()
for job in "$root"/schemas/examples/valid/*.json; do
  name=$(basename "$job" .json)
  if "$dlcc" solve "$job" --out "$work/$name" > "$work/$name.stdout"; then ok; else bad "$name exit $?"; continue; fi
  [ -s "$work/$name/given_path_series.csv" ] && ok || bad "$name: no CSV"
  cmp -s <("$node" -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1]));console.log(r.given_path.dlcc_kg)' "$work/$name/result.json") \
         <("$node" -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1]));console.log(r.given_path.dlcc_kg)' "$work/$name.stdout") \
    && ok || bad "$name: stdout and result.json differ"
  results+=("$work/$name/result.json")
done
"$node" "$root/tests/schema/validate_examples.mjs" --result "${results[@]}" > "$work/ajv.log" 2>&1 && ok || { cat "$work/ajv.log"; bad "results fail result.schema.json"; }

for example in "$root"/schemas/examples/invalid/*.json; do
  name=$(basename "$example" .json)
  "$node" -e 'const e=JSON.parse(require("fs").readFileSync(process.argv[1]));process.stdout.write(JSON.stringify(e.job))' "$example" > "$work/$name.job.json"
  pointer=$("$node" -e 'const e=JSON.parse(require("fs").readFileSync(process.argv[1]));process.stdout.write(e.expect[0].pointer)' "$example")
  set +e; "$dlcc" solve "$work/$name.job.json" > /dev/null 2> "$work/$name.stderr"; code=$?; set -e
  if [ "$code" -ne 2 ]; then bad "$name: exit $code, expected 2"; continue; fi
  "$node" -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1]));if(!r.problems.some(p=>p.pointer===process.argv[2]))process.exit(1)' "$work/$name.stderr" "$pointer" \
    && ok || bad "$name: stderr does not name $pointer"
done

set +e; "$dlcc" solve "$work/does-not-exist.json" > /dev/null 2>&1; code=$?; set -e
[ "$code" -eq 2 ] && ok || bad "missing file: exit $code"
echo "{" > "$work/broken.json"
set +e; "$dlcc" solve "$work/broken.json" > /dev/null 2> "$work/broken.stderr"; code=$?; set -e
[ "$code" -eq 2 ] && grep -q not_json "$work/broken.stderr" && ok || bad "broken JSON: exit $code"
# Invalid UTF-8 in a string: a problem (exit 2), its message with U+FFFD where the byte was, not an
# internal error; the problem type is dlccd's.
sed 's/arm2 line task/arm2 \xff line/' "$root/schemas/examples/valid/arm2-line.json" > "$work/utf8.json"
set +e; "$dlcc" solve "$work/utf8.json" > /dev/null 2> "$work/utf8.stderr"; code=$?; set -e
[ "$code" -eq 2 ] && grep -q not_json "$work/utf8.stderr" && grep -q "https://dlcc.dev/problems/invalid-job" "$work/utf8.stderr" \
  && ! grep -q "internal error" "$work/utf8.stderr" && ok || { cat "$work/utf8.stderr"; bad "invalid UTF-8: exit $code"; }

# A study where no start converges (the arm2 line in 0.2 s, one start): exit 0, status
# infeasible, no DLCC, the start's iterations in `history` and an explanation that says where the
# dynamics stay open.
"$node" -e 'const fs=require("fs");const j=JSON.parse(fs.readFileSync(process.argv[1]));j.task.duration_s=0.2;
  j.solver={ipopt_crosscheck:false,starts:[{type:"joint_line"}]};j.verification={enabled:false};j.refine={enabled:false};
  process.stdout.write(JSON.stringify(j))' "$root/schemas/examples/valid/arm2-line.json" > "$work/too-fast.json"
if "$dlcc" solve "$work/too-fast.json" --out "$work/too-fast" > /dev/null; then
  "$node" -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1])).optimal;
    if(r.status!=="infeasible"||r.dlcc_kg!==null||!(r.history.length>0)||!r.explanation.includes("The largest Euler defect"))
      {console.log(JSON.stringify({status:r.status,explanation:r.explanation}));process.exit(1)}' "$work/too-fast/result.json" \
    && ok || bad "too-fast: no history or explanation"
  "$node" "$root/tests/schema/validate_examples.mjs" --result "$work/too-fast/result.json" > "$work/ajv2.log" 2>&1 && ok \
    || { cat "$work/ajv2.log"; bad "too-fast result fails result.schema.json"; }
else
  bad "too-fast: exit $?"
fi

# Driven joints (robot.motions): a gait that never moves (constant values, a Fourier series
# without terms, samples all equal) gives the standing result bit for bit, every number but the
# clocks'; the swaying example's starts agree, Ipopt agrees, and the result lists the driven joints.
"$node" -e 'const fs=require("fs");const j=JSON.parse(fs.readFileSync(process.argv[1]));
  j.robot.motions={l_knee:{constant_rad:0},r_hip:{fourier:{period_s:1,mean_rad:0}},r_knee:{samples:{t_s:[0,1],q_rad:[0,0]}}};
  process.stdout.write(JSON.stringify(j))' "$root/schemas/examples/valid/biped10-line.json" > "$work/frozen.json"
if "$dlcc" solve "$work/frozen.json" > "$work/frozen.result.json" \
   && "$dlcc" solve "$root/schemas/examples/valid/biped10-line.json" > "$work/standing.result.json"; then
  "$node" -e 'const fs=require("fs");
    const clock=(k)=>k==="timings"||k==="job_name"||k.endsWith("time_s")||k.endsWith("elapsed_s");
    const strip=(v)=>Array.isArray(v)?v.map(strip):v&&typeof v==="object"?Object.fromEntries(Object.entries(v).filter(([k])=>!clock(k)).map(([k,x])=>[k,strip(x)])):v;
    const a=JSON.stringify(strip(JSON.parse(fs.readFileSync(process.argv[1])))),b=JSON.stringify(strip(JSON.parse(fs.readFileSync(process.argv[2]))));
    if(a!==b||a.length<10000){let i=0;while(a[i]===b[i])i++;console.log(a.length,b.length,a.slice(i-80,i+80));process.exit(1)}' \
    "$work/frozen.result.json" "$work/standing.result.json" && ok || bad "a frozen gait differs from standing"
else
  bad "frozen gait: exit $?"
fi
if "$dlcc" solve "$root/schemas/examples/valid/biped10-line-legs-swaying.json" --no-series > "$work/sway.json"; then
  "$node" -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1]));const o=r.optimal,c=r.crosscheck.ipopt;
    if(r.robot.driven_joints.length!==5||o.status!=="converged"||o.agreement.agreeing!==o.agreement.total||
       c.status!=="converged"||!(Math.abs(c.dlcc_kg-o.dlcc_kg)<=1e-6*o.dlcc_kg)||!(r.given_path.dlcc_kg>0))
      {console.log(JSON.stringify({robot:r.robot,status:o.status,agreement:o.agreement,ipopt:c}));process.exit(1)}' "$work/sway.json" \
    && ok || bad "the swaying biped: not converged, not agreed or not cross-checked"
else
  bad "swaying biped: exit $?"
fi

# A support schedule (the split-stance example): the optimal trajectory's CSV bounds every node
# by its own phase (the left toe until 0.2 s, the right toe after), and the certificate names the
# edge of the feet.
if "$dlcc" solve "$root/schemas/examples/valid/biped10-line-split-stance.json" --out "$work/split" > /dev/null; then
  "$node" -e 'const fs=require("fs");const rows=fs.readFileSync(process.argv[1],"utf8").trim().split("\n").map((l)=>l.split(","));
    const col=rows[0].indexOf("zmp_upper_m"),t=rows[0].indexOf("t_s");const at=(s)=>Number(rows.find((r,i)=>i>0&&Math.abs(Number(r[t])-s)<1e-9)[col]);
    const r=JSON.parse(fs.readFileSync(process.argv[2]));
    if(!(Math.abs(at(0)-0.072)<1e-12&&Math.abs(at(0.2)-0.072)<1e-12&&at(0.225)>0.17&&at(1)>0.17)||!r.given_path.explanation.includes("the front toe, in double support"))
      {console.log(at(0),at(0.2),at(0.225),at(1),r.given_path.explanation);process.exit(1)}' "$work/split/optimal_trajectory.csv" "$work/split/result.json" \
    && ok || bad "split stance: the CSV bounds or the certificate miss the support phases"
else
  bad "split stance: exit $?"
fi

# The walking biped (biped10-line-walking, solved above with every example): each node's ZMP
# bounds follow the feet that stand (both feet at first, the right foot alone at 0.6 s, both again
# at 0.95 s with the left foot 0.06 m ahead), the certificate names the right toe in single
# support, the four starts agree, Ipopt cold converges, the refinement converges.
"$node" -e 'const r=JSON.parse(require("fs").readFileSync(process.argv[1]));const t=r.optimal.trajectory;
  const lo=t.zmp_lower_by_node_m,hi=t.zmp_upper_by_node_m,near=(a,b)=>Math.abs(a-b)<1e-9;
  const ok=near(lo[0],-0.08)&&near(hi[0],0.072)&&near(lo[24],-0.02)&&near(hi[24],0.102)&&near(hi[38],0.132)&&
    r.robot.support_phases.some((p)=>p.stance==="right")&&r.given_path.explanation.includes("the toe of the right foot, in single support")&&
    r.optimal.agreement.agreeing===4&&r.crosscheck.ipopt.cold.status==="converged"&&r.refined.status==="converged";
  if(!ok){console.log(lo[0],hi[0],lo[24],hi[24],hi[38],r.given_path.explanation,r.optimal.agreement.verdict,r.crosscheck.ipopt.cold.status,r.refined.status);process.exit(1)}' \
  "$work/biped10-line-walking/result.json" && ok || bad "walking biped: node bounds, certificate, agreement, Ipopt or refinement"

# An internal error (here the output folder cannot be written: a file is in its way): exit 1,
# saying where, and nothing on stdout.
: > "$work/in-the-way"
set +e; "$dlcc" solve "$root/schemas/examples/valid/arm2-line.json" --out "$work/in-the-way/result" \
  > "$work/blocked.stdout" 2> "$work/blocked.stderr"; code=$?; set -e
[ "$code" -eq 1 ] && grep -q "cannot write into" "$work/blocked.stderr" && [ ! -s "$work/blocked.stdout" ] \
  && ok || { cat "$work/blocked.stderr"; bad "unwritable output: exit $code, expected 1"; }

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
