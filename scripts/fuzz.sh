#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (a separate configure in
# ${OCPLAB_FUZZ_BUILD_DIR:-build-fuzz}: only the libraries they link, with ASan +
# UBSan) and runs each for the given time (default 60 s).  Fails on the first
# crash, sanitizer report, leak, timeout or unexpected exception; the input
# that triggered it is left in <build>/artifacts/.  docs/reliability.md.
#   scripts/fuzz.sh [seconds]
# Extra libFuzzer flags: OCPLAB_FUZZ_FLAGS (e.g. "-runs=1000000" replaces the time limit).
# The mutation seed is fixed (OCPLAB_FUZZ_SEED, default 1) so that a CI smoke run
# explores the same inputs every time; OCPLAB_FUZZ_SEED=0 lets libFuzzer pick one
# (what the long local campaigns use).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# ccache (the compiler launcher when installed, CMakeLists.txt): hash paths relative to the
# repository and not the working directory, so identical compilations in any build directory hit.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-true}"
# ccache does not hash the coverage ignorelist the compile flags name: make it.
export CCACHE_EXTRAFILES="${CCACHE_EXTRAFILES:+$CCACHE_EXTRAFILES:}$root/fuzz/coverage_ignorelist.txt"
seconds="${1:-60}"
build="${OCPLAB_FUZZ_BUILD_DIR:-$root/build-fuzz}"
jobs="${OCPLAB_JOBS:-$(nproc)}"
bash "$root/scripts/install_deps.sh"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DOCPLAB_FUZZ=ON >/dev/null
cmake --build "$build" -j "$jobs" --target fuzz_scenario fuzz_qp_json fuzz_qp_seeds

# Seeds: the shipped scenarios and the bad-input cases (fuzz/corpus/scenario),
# the committed QP dumps plus the generator's fresh ones.  New inputs the fuzzer
# finds go to <build>/corpus/<target> (the first, writable corpus directory).
mkdir -p "$build/corpus/scenario" "$build/corpus/qp" "$build/corpus/qp_seeds" "$build/artifacts"
"$build/bin/fuzz_qp_seeds" "$build/corpus/qp_seeds"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
flags=(-max_total_time="$seconds" -seed="${OCPLAB_FUZZ_SEED:-1}" -timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1
       -artifact_prefix="$build/artifacts/")
# shellcheck disable=SC2206
extra=(${OCPLAB_FUZZ_FLAGS:-})

run() {
  local name="$1"; shift
  echo "fuzz.sh: $name for ${seconds} s"
  local start=$SECONDS
  if ! "$build/bin/$name" "${flags[@]}" "${extra[@]}" "$@" 2>"$build/$name.log"; then
    tail -n 60 "$build/$name.log"
    echo "fuzz.sh: $name FAILED (log: $build/$name.log, input: $build/artifacts/)" >&2
    return 1
  fi
  grep -E "^stat::number_of_executed_units|^Done" "$build/$name.log" || true
  echo "fuzz.sh: $name clean after $((SECONDS - start)) s"
}

run fuzz_scenario -dict="$root/fuzz/scenario.dict" "$build/corpus/scenario" "$root/fuzz/corpus/scenario" \
  "$root/problems/freeflyer/scenarios"
run fuzz_qp_json -dict="$root/fuzz/qp_json.dict" "$build/corpus/qp" "$root/fuzz/corpus/qp" "$build/corpus/qp_seeds"
