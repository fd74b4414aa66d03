#!/usr/bin/env bash
# Builds the whole test suite with AddressSanitizer + UndefinedBehaviorSanitizer
# (OCPLAB_SANITIZE=ON, GCC, -O1, no benchmarks) in ${OCPLAB_SAN_BUILD_DIR:-build-san}
# and runs it with ctest.  Any sanitizer report aborts the test that triggered it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# ccache (the compiler launcher when installed, CMakeLists.txt): hash paths relative to the
# repository and not the working directory, so identical compilations in any build directory hit.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-true}"
build="${OCPLAB_SAN_BUILD_DIR:-$root/build-san}"
jobs="${OCPLAB_JOBS:-$(nproc)}"
bash "$root/scripts/install_deps.sh"
start=$(date +%s)
# -O1: the sanitizers' documented setting (usable stack traces, a fraction of -O0's
# test time); -g1 for line numbers in reports; asserts (Eigen's bounds checks) stay on.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
  -DOCPLAB_SANITIZE=ON -DOCPLAB_BUILD_TESTS=ON -DOCPLAB_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "$jobs"
built=$(date +%s)
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$build" --output-on-failure -j "$jobs"
done_t=$(date +%s)
echo "test_sanitized: build $((built - start)) s, tests $((done_t - built)) s"
