#!/usr/bin/env bash
# Runs every libFuzzer target for SECONDS each on a seed corpus made from schemas/examples (jobs,
# invalid jobs, sweeps, schedules) and a list of cron expressions; prints executions and any
# crash. Usage: tests/fuzz/run.sh BUILD_DIR [SECONDS]   (BUILD_DIR configured with
# CC=clang CXX=clang++ -DDLCC_BUILD_FUZZERS=ON). Crashes land in BUILD_DIR/fuzz-artifacts/.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$1; seconds=${2:-60}
corpus=$build/fuzz-corpus; artifacts=$build/fuzz-artifacts
mkdir -p "$corpus/job" "$corpus/sweep" "$corpus/cron" "$artifacts"
cp "$root"/schemas/examples/valid/*.json "$corpus/job/"
for f in "$root"/schemas/examples/invalid/*.json; do
  node -e 'const e=JSON.parse(require("fs").readFileSync(process.argv[1]));process.stdout.write(JSON.stringify(e.job))' "$f" \
    > "$corpus/job/$(basename "$f")"
done
cp "$root"/schemas/examples/sweeps/*.json "$root"/schemas/examples/schedules/*.json "$corpus/sweep/"
i=0
for e in "* * * * *" "0 2 * * *" "*/15 9-17 * * MON-FRI" "30 2 * * *" "0 0 13 * FRI" "0 0 29 2 *" \
         "5,10-20/3 1-23/2 1,15 JAN-JUN SUN" "0 0 30 2 *" "0-59/7 */5 */3 */2 */2" "61 * * * *"; do
  printf '\0\0\0\0%s' "$e" > "$corpus/cron/seed$((i++))"
done
export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp"
status=0
for target in fuzz_job_decoder:job fuzz_sweep_schedule:sweep fuzz_cron:cron; do
  name=${target%%:*}; dir=$corpus/${target##*:}
  echo "== $name, $seconds s"
  if ! "$build/tests/fuzz/$name" "$dir" -max_total_time="$seconds" -max_len=65536 -timeout=10 \
       -rss_limit_mb=2048 -artifact_prefix="$artifacts/$name-" -print_final_stats=1 \
       > "$build/$name.log" 2>&1; then
    status=1; echo "CRASH or failure: see $build/$name.log and $artifacts/"
  fi
  grep -E "stat::number_of_executed_units|stat::new_units_added|stat::peak_rss_mb" "$build/$name.log" | tr '\n' ' '
  echo
done
exit $status
