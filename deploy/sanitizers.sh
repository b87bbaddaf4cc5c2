#!/usr/bin/env bash
# Sanitizer runs of issue 9, one build after the other (never two at once: 2 cores), each only
# of the targets its tests need. Everything of ours is instrumented but the numerics (engine/,
# -DDLCC_SANITIZE_ENGINE=OFF; its parallel starts stay instrumented): an instrumented solve is
# 10-20x slower, which the daemon's solving tests cannot afford in CI.
#   asan  AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer (-DDLCC_SANITIZE=ON) in
#         build-asan: jobs_tests, store_tests (SQLite and PostgreSQL) and the whole daemon suite
#         on SQLite, whose instrumented dlccd runs every job, the HTTP front end and the store,
#         plus the SharedQueue tests on PostgreSQL.
#   tsan  ThreadSanitizer (-DDLCC_SANITIZE_THREAD=ON) in build-tsan: store_tests (concurrent
#         claimers, two instances firing schedules and migrating at once) and the concurrency
#         tests of the daemon suite (200 concurrent submissions, cancellation, SIGTERM, event
#         streams, sweeps, schedules across kill -9, the SharedQueue tests on PostgreSQL).
#   fuzz  libFuzzer (clang, ASan + UBSan + LSan) in build-fuzz: each target of tests/fuzz for
#         DLCC_FUZZ_SECONDS (20) on the seeds from schemas/examples (tests/fuzz/run.sh).
# Usage: deploy/sanitizers.sh [asan] [tsan] [fuzz]      (no argument: all three, in that order)
# Any sanitizer report fails the script: ASan and UBSan stop the process at the first error,
# TSan reports make it exit non-zero, and every report any process (the test binaries and each
# dlccd they start) writes lands in DIR/sanitizer-logs/, which must stay empty.
# Environment: DLCC_SANITIZER_ROOT (where the build-* folders go; default the repository),
# DLCC_JOBS (ninja and ctest jobs, 2), DLCC_FUZZ_SECONDS, DLCC_TEST_POSTGRES_ADMIN_URL (a
# PostgreSQL server for the store tests; without it one is started here, as deploy/test.sh does).
# Uses clang when installed (deploy/setup-debian.sh installs it; it builds these about three
# times faster than GCC here), else the default compiler. Times of each part: docs/RELIABILITY.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${DLCC_SANITIZER_ROOT:-$root}
jobs=${DLCC_JOBS:-2}
parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(asan tsan fuzz)
for p in "${parts[@]}"; do
  case $p in asan|tsan|fuzz) ;; *) echo "usage: $0 [asan] [tsan] [fuzz]" >&2; exit 2 ;; esac
done

compiler=()
if command -v clang++ >/dev/null 2>&1; then compiler=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++); fi
supp=$root/tests/sanitizers

stamp() { date +%s; }
took() { echo "== $1: $(( $(stamp) - $2 )) s"; }

# Configures BUILD (fresh when its cache names another compiler) with FLAGS...
configure() {
  local build=$1; shift
  local want=c++
  [ ${#compiler[@]} -gt 0 ] && want=clang++
  if [ -f "$build/CMakeCache.txt" ] && ! grep -q "^CMAKE_CXX_COMPILER:.*$want\$" "$build/CMakeCache.txt"; then
    rm -rf "$build/CMakeCache.txt" "$build/CMakeFiles"
  fi
  mkdir -p "$build"
  # -O2 with line tables only: symbolised reports, a third of the compile time of -g.
  cmake -S "$root" -B "$build" -G Ninja "${compiler[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG" \
    -DDLCC_BUILD_BENCHMARKS=OFF "$@" > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
}

# Reports written by any process; fails when there is one.
check_logs() {
  local logs=$1 name=$2
  if compgen -G "$logs/*" > /dev/null; then
    echo "== $name: sanitizer reports:"
    for f in "$logs"/*; do echo "--- $f"; head -n 80 "$f"; done
    return 1
  fi
  echo "== $name: no sanitizer report"
}

# A PostgreSQL server for the store tests, unless one is given.
services=""
cleanup() {
  if [ -n "$services" ]; then
    "$root/tests/services/postgres.sh" stop "$services/pg" || true
    rm -rf "$services"
  fi
}
trap cleanup EXIT
need_pg=0
for p in "${parts[@]}"; do [ "$p" = fuzz ] || need_pg=1; done
if [ $need_pg = 1 ] && [ -z "${DLCC_TEST_POSTGRES_ADMIN_URL:-}" ]; then
  services=$(mktemp -d /tmp/dlcc-san-services.XXXXXX)
  chmod 755 "$services"
  "$root/tests/services/postgres.sh" start "$services/pg"
  set -a
  # shellcheck disable=SC1091
  . "$services/pg/env"
  set +a
fi

status=0
# The concurrency tests of the daemon suite (ctest names; "postgresql." runs them on PostgreSQL).
concurrency='DaemonInput\.TwoHundred|DaemonJobs\.(Cancel|Sigterm|EventStream|KillNine)|DaemonSweeps\.Cancel|DaemonSchedules\.EveryMinute|SharedQueue\.'

run_asan() {
  local build=$out/build-asan logs=$out/build-asan/sanitizer-logs t0 t1
  t0=$(stamp)
  configure "$build" -DDLCC_SANITIZE=ON -DDLCC_SANITIZE_THREAD=OFF -DDLCC_SANITIZE_ENGINE=OFF
  ninja -C "$build" -j "$jobs" dlccd dlcc jobs_tests store_tests daemon_tests
  took "asan build" "$t0"
  rm -rf "$logs"; mkdir -p "$logs"
  t1=$(stamp)
  # (LSan: urdfdom's own leaks, as in the fuzzers.)
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:exitcode=66:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:log_path=$logs/asan"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:exitcode=66:log_path=$logs/ubsan"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
  # Instrumented solves are 2-3x slower: relaxes only the 1 s cancellation promise.
  export DLCC_TEST_SLOW_BUILD=1
  (cd "$build" && ctest --output-on-failure -j "$jobs" --timeout 900 \
     -R "^(JobDecoder|Cron[A-Za-z]*|Calendar|TimeZone|Backends/JobStoreContract|PostgresStore|StoreUrl|Daemon[A-Za-z]*|postgresql\.SharedQueue)\.") || status=1
  unset ASAN_OPTIONS UBSAN_OPTIONS LSAN_OPTIONS DLCC_TEST_SLOW_BUILD
  check_logs "$logs" asan || status=1
  took "asan tests" "$t1"
}

run_tsan() {
  local build=$out/build-tsan logs=$out/build-tsan/sanitizer-logs t0 t1
  t0=$(stamp)
  configure "$build" -DDLCC_SANITIZE_THREAD=ON -DDLCC_SANITIZE=OFF -DDLCC_SANITIZE_ENGINE=OFF
  ninja -C "$build" -j "$jobs" dlccd dlcc store_tests daemon_tests
  took "tsan build" "$t0"
  rm -rf "$logs"; mkdir -p "$logs"
  t1=$(stamp)
  export TSAN_OPTIONS="halt_on_error=0:exitcode=66:second_deadlock_stack=1:suppressions=$supp/tsan.supp:log_path=$logs/tsan"
  # An instrumented ILP iteration is 10-20x slower: the 1 s cancellation promise cannot hold.
  export DLCC_TEST_SLOW_BUILD=1
  (cd "$build" && ctest --output-on-failure -j "$jobs" --timeout 900 \
     -R "^(Backends/JobStoreContract|PostgresStore)\.|^(postgresql\.)?($concurrency)") || status=1
  unset TSAN_OPTIONS DLCC_TEST_SLOW_BUILD
  check_logs "$logs" tsan || status=1
  took "tsan tests" "$t1"
}

run_fuzz() {
  local build=$out/build-fuzz t0
  if ! command -v clang++ >/dev/null 2>&1; then
    echo "== fuzz: clang is not installed (deploy/setup-debian.sh installs it)"; status=1; return
  fi
  t0=$(stamp)
  configure "$build" -DDLCC_BUILD_FUZZERS=ON -DDLCC_BUILD_TESTS=OFF -DDLCC_SANITIZE=OFF -DDLCC_SANITIZE_THREAD=OFF
  ninja -C "$build" -j "$jobs" fuzz_job_decoder fuzz_sweep_schedule fuzz_cron
  took "fuzz build" "$t0"
  t0=$(stamp)
  rm -rf "$build/fuzz-artifacts"
  "$root/tests/fuzz/run.sh" "$build" "${DLCC_FUZZ_SECONDS:-20}" || status=1
  took "fuzz run" "$t0"
}

t_all=$(stamp)
for p in "${parts[@]}"; do "run_$p"; done
took "sanitizers.sh ${parts[*]}" "$t_all"
[ $status = 0 ] && echo "== sanitizers: all clean" || echo "== sanitizers: FAILED"
exit $status
