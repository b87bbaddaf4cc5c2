#!/usr/bin/env bash
# The whole test suite: install what is missing, build, install the npm packages of the schema
# checker (build.sh installs the dashboard's), start a throwaway PostgreSQL server and a
# single-node Slurm cluster, run every ctest test (unit, property, golden, integration, browser,
# postgresql, slurm, reliability), stop them.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup-debian.sh"
"$root/deploy/build.sh"
(cd "$root/tests/schema" && npm ci --silent --no-audit --no-fund)

# The real services the tests use, started here and stopped by PID on any exit.
services=$(mktemp -d /tmp/dlcc-services.XXXXXX)
chmod 755 "$services"
stop_services() {
  "$root/tests/services/slurm.sh" stop "$services/slurm" || true
  "$root/tests/services/postgres.sh" stop "$services/pg" || true
  rm -rf "$services"
}
trap stop_services EXIT
"$root/tests/services/postgres.sh" start "$services/pg"
"$root/tests/services/slurm.sh" start "$services/slurm"
set -a
# shellcheck disable=SC1091
. "$services/pg/env"
# shellcheck disable=SC1091
. "$services/slurm/env"
set +a

# A test whose service is missing fails here instead of skipping (tests/support/required_service.h,
# the Python tests): a run that lost PostgreSQL, Slurm or the tmpfs mount cannot pass quietly.
export DLCC_TEST_REQUIRE_SERVICES=1

cd "${DLCC_BUILD_DIR:-$root/build}"
log=$(mktemp /tmp/dlcc-ctest.XXXXXX)
status=0
ctest --output-on-failure -j "${DLCC_JOBS:-2}" "$@" 2>&1 | tee "$log" || status=$?
# Every registered test applies to its variant, so none may be skipped (DLCC_EXPECTED_SKIPS to
# allow some on purpose).
skipped=$(grep -c '(Skipped)$' "$log" || true)
rm -f "$log"
echo "skipped tests: $skipped (expected at most ${DLCC_EXPECTED_SKIPS:-0})"
if [ "$skipped" -gt "${DLCC_EXPECTED_SKIPS:-0}" ]; then
  echo "deploy/test.sh: $skipped tests skipped, more than ${DLCC_EXPECTED_SKIPS:-0}" >&2
  [ "$status" -ne 0 ] || status=9
fi
exit "$status"
