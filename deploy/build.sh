#!/usr/bin/env bash
# Configures and builds dlcc into build/ (Release, ninja). Extra CMake arguments may be given in
# DLCC_CMAKE_ARGS (CI sets -DDLCC_WERROR=ON). One configuration at a time: this machine kind has
# 2 cores, so ninja runs 2 jobs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${DLCC_BUILD_DIR:-$root/build}
# The dashboard's npm packages (uPlot) must be there before CMake builds the pages.
(cd "$root/clients/dashboard" && npm ci --silent --no-audit --no-fund)
# shellcheck disable=SC2086
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${DLCC_CMAKE_ARGS:-} > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
ninja -C "$build" -j "${DLCC_JOBS:-2}"
