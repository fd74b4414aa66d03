#!/usr/bin/env bash
# Configures and builds ocplab into ${OCPLAB_BUILD_DIR:-build} (Release by default).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
type="${OCPLAB_BUILD_TYPE:-Release}"
jobs="${OCPLAB_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="$type" ${OCPLAB_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j "$jobs"
