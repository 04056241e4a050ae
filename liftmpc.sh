#!/usr/bin/env bash
# liftmpc driver: ./liftmpc.sh demo | test | build | bench
#   demo   install missing packages, build (Release), run the closed-loop demo
#   test   install missing packages, build (Release), run every test (ctest)
#   build  install missing packages and build only
#   bench  build, then run liftmpc-bench with the remaining arguments
# Environment: BUILD_DIR (default build), JOBS (default: nproc), CMAKE_ARGS.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"

build() {
  ./scripts/setup.sh
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-} >/dev/null
  cmake --build "$build_dir" -j "$jobs"
}

cmd="${1:-help}"
shift || true
case "$cmd" in
  build) build ;;
  test)
    build
    ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "$@"
    ;;
  demo)
    build
    ./scripts/demo.sh "$build_dir" "$@"
    ;;
  bench)
    build
    "$build_dir/bench/liftmpc-bench" "$@"
    ;;
  *)
    sed -n '2,8p' "$0"
    exit 2
    ;;
esac
