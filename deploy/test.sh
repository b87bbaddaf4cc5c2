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

cd "${DLCC_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "${DLCC_JOBS:-2}" "$@"
