#!/usr/bin/env bash
# Builds the Debian packages (docs/packaging.md) in a separate, portable build tree:
#   scripts/package.sh [BUILD_DIR=build-deb]
# -> BUILD_DIR/liftmpc_<version>-1_<arch>.deb, BUILD_DIR/liftmpc-dev_<version>-1_<arch>.deb
# Portable: no -march=native (the binaries run on any x86-64), no tests.
# Install: sudo apt install ./BUILD_DIR/liftmpc_*.deb [./BUILD_DIR/liftmpc-dev_*.deb]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-build-deb}"
cd "$here"
./scripts/setup.sh
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLIFTMPC_PORTABLE=ON \
  -DLIFTMPC_BUILD_TESTS=OFF ${CMAKE_ARGS:-}
cmake --build "$build_dir" -j "${JOBS:-$(nproc)}"
(cd "$build_dir" && cpack -G DEB)
ls -l "$build_dir"/liftmpc*.deb
