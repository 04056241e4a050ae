#!/usr/bin/env bash
# The main job: see README. Argument: the build directory.
set -euo pipefail
build_dir="${1:-build}"
echo "[demo] no demo built yet in $build_dir" >&2
exit 1
