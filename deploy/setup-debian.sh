#!/usr/bin/env bash
# Installs every Debian 12 package dlcc needs to build, run and test. Idempotent and quiet.
# clang (with its sanitizer and libFuzzer runtimes) is for deploy/sanitizers.sh and tests/fuzz.
# PostgreSQL and Slurm (with munge) are for the multi-machine store and executor and their tests
# (tests/services/postgres.sh and slurm.sh start throwaway instances of their own, whatever a
# package may have started).
# Usage: deploy/setup-debian.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev libceres-dev libsundials-dev liburdfdom-dev
  coinor-libclp-dev libglpk-dev coinor-libipopt-dev
  nlohmann-json3-dev libcli11-dev
  libcpp-httplib-dev libsqlite3-dev libarchive-dev libspdlog-dev libfmt-dev libtomlplusplus-dev
  sqlite3 curl python3 tzdata
  libpqxx-dev postgresql slurm-wlm munge
  chromium
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
  nodejs npm
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# nodejs from other sources ships npm inside; do not ask apt for npm then.
if command -v npm >/dev/null 2>&1; then
  filtered=()
  for p in "${missing[@]}"; do [ "$p" = npm ] || [ "$p" = nodejs ] || filtered+=("$p"); done
  missing=("${filtered[@]}")
fi

if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: all packages present"
fi
