#!/usr/bin/env bash
# The whole test suite: install what is missing, build, install the npm packages of the schema
# checker (build.sh installs the dashboard's), run every ctest test (unit, property, golden,
# integration, browser).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup-debian.sh"
"$root/deploy/build.sh"
(cd "$root/tests/schema" && npm ci --silent --no-audit --no-fund)
cd "${DLCC_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "${DLCC_JOBS:-2}" "$@"
