#!/usr/bin/env bash
# Sanitizer runs (issue 16): the test suite built and run under ThreadSanitizer, and under
# AddressSanitizer + UndefinedBehaviorSanitizer, each in a build folder of its own
# (build-tsan, build-asan), then every fuzz target in tools/fuzz for a bounded time. Any
# sanitizer report fails the run (halt_on_error, -fno-sanitize-recover), as does any failing
# test. Usage: scripts/sanitize.sh [tsan|asan|fuzz]... (default: all three, in that order).
# REFMAP_JOBS (default 2) sets the build and test parallelism; REFMAP_FUZZ_SECONDS (default 60)
# each fuzz target's time.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${REFMAP_JOBS:-2}
fuzz_seconds=${REFMAP_FUZZ_SECONDS:-60}
steps=("$@")
[ ${#steps[@]} -eq 0 ] && steps=(tsan asan fuzz)

export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi

# build_and_test DIR FLAGS: configure, build the suite, run ctest (the fuzz test excluded: it
# is built with its own sanitizers and run below).
build_and_test() {
  local dir=$1 flags=$2
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREFMAP_WERROR=ON -DREFMAP_BUILD_BENCH=OFF \
    "${launcher[@]}" -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags"
  cmake --build "$dir" -j"$jobs"
  (cd "$dir" && ctest --output-on-failure -j"$jobs" --timeout 1800 -E '^fuzz\.')
}

for step in "${steps[@]}"; do
  start=$(date +%s)
  case $step in
    tsan)
      export TSAN_OPTIONS="halt_on_error=1 abort_on_error=1 second_deadlock_stack=1 history_size=4"
      build_and_test build-tsan "-fsanitize=thread -g -O1"
      ;;
    asan)
      export ASAN_OPTIONS="halt_on_error=1 abort_on_error=1 detect_leaks=1 strict_string_checks=1"
      export UBSAN_OPTIONS="halt_on_error=1 print_stacktrace=1"
      build_and_test build-asan "-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
      ;;
    fuzz)
      # The fuzz targets carry libFuzzer + ASan + UBSan themselves (tools/fuzz/CMakeLists.txt).
      cmake --build "${REFMAP_BUILD_DIR:-build}" -j"$jobs" --target scip_parser_fuzz
      for target in "${REFMAP_BUILD_DIR:-build}"/bin/*_fuzz; do
        corpus=$(mktemp -d)
        cp tools/fuzz/seeds/* "$corpus"/ 2>/dev/null || true
        "$target" -seed=1 -max_total_time="$fuzz_seconds" -max_len=16384 -print_final_stats=1 "$corpus"
        rm -rf "$corpus"
      done
      ;;
    *)
      echo "sanitize.sh: unknown step '$step' (tsan, asan, fuzz)" >&2
      exit 2
      ;;
  esac
  echo "sanitize.sh: $step passed in $(( $(date +%s) - start )) s"
done
