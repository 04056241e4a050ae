#!/usr/bin/env bash
# Installs the Debian 12 packages liftmpc needs that are not installed yet.
# Idempotent: when everything is present it does nothing (no network access).
set -euo pipefail
packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libceres-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev
  gnuplot-nox
  dpkg-dev
  pybind11-dev python3-dev python3-numpy
  openssl
  cyclonedds-dev cyclonedds-tools
  clang libclang-rt-14-dev
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[setup] all ${#packages[@]} packages present"
  exit 0
fi
echo "[setup] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
