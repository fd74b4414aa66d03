#!/usr/bin/env bash
# Configures and builds ocplab into ${OCPLAB_BUILD_DIR:-build} (Release by default).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# ccache (the compiler launcher when installed, CMakeLists.txt): hash paths relative to the
# repository and not the working directory, so identical compilations in any build directory hit.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-true}"
build="${OCPLAB_BUILD_DIR:-$root/build}"
type="${OCPLAB_BUILD_TYPE:-Release}"
jobs="${OCPLAB_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="$type" ${OCPLAB_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j "$jobs"
