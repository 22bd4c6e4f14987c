#!/usr/bin/env bash
# Sanitizer runs (issue 16, docs/testing.md): the test suite built and run under
# ThreadSanitizer, and under AddressSanitizer + UndefinedBehaviorSanitizer, each in a build
# folder of its own (build-tsan, build-asan), then every fuzz target in tools/fuzz for a bounded
# time. Any sanitizer report fails the run, from a test binary or from any process a test
# starts (refmapd, refmap-sim, ...): halt_on_error, -fno-sanitize-recover, and every report is
# also written under DIR/sanitizer-reports, which must stay empty. Any failing test fails it.
# Usage: scripts/sanitize.sh [--build-only] [tsan|asan|fuzz]... (default: all three, in order).
# With tsan before asan, the ASan tree is built under `nice -n 19` while the TSan suite runs:
# that suite mostly waits on sockets and child processes (its HTTP tests: 80 s of wall time for
# 14 s of CPU), so the build takes the idle CPU and the tests keep theirs.
# --build-only configures and builds the trees and stops (each finished tree gets a stamp,
# DIR/.sanitize-built). .ci/run starts `nice -n 19 scripts/sanitize.sh --build-only tsan asan`
# before ./test.sh, so the trees build in the CPU that the normal build and suite leave idle,
# and names in REFMAP_SANITIZE_BUILDER the file the builder writes "done" or "failed" to when
# it ends: the suites then wait for their tree's stamp instead of building it.
# REFMAP_JOBS (default 2) sets the build and test parallelism; REFMAP_FUZZ_SECONDS (default 45)
# each fuzz target's time; REFMAP_BUILD_DIR (default build) the normal build the fuzz targets
# come from (./test.sh builds them).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${REFMAP_JOBS:-2}
fuzz_seconds=${REFMAP_FUZZ_SECONDS:-45}
build_only=false
if [ "${1:-}" = --build-only ]; then
  build_only=true
  shift
fi
builder=${REFMAP_SANITIZE_BUILDER:-}
steps=("$@")
[ ${#steps[@]} -eq 0 ] && steps=(tsan asan fuzz)

export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi

# build_and_test DIR FLAGS: configure, build the suite, run ctest. What the suite does not run
# is left out (benchmarks; the fuzz targets, which carry their own sanitizers and are run below
# from the normal build). -O1 instead of RelWithDebInfo's -O2: the builds dominate the cost and
# -O1 keeps the sanitizers' stacks exact. -g1 (line tables and functions, no variables) gives
# the reports their file:line and costs about 30 % less compile time than -g (live_session.cpp
# under TSan: 22.5 s against 31.8 s of CPU, a 15 MB object against 37 MB). Warnings are the normal build's job (-Werror there):
# GCC 12 at -O1 with instrumentation warns falsely inside Boost.Asio's headers
# (-Wmismatched-new-delete on its coroutine frames), so these trees do not add -Werror.
# Unity builds (CMAKE_UNITY_BUILD, batches of 8 files of a target): the test files of a target
# instantiate the same Boost.Beast, Asio and GoogleTest templates, and each file pays for them
# again; four HTTP test files compile under TSan in 28 s of CPU as one unit against 95 s apart.
# The normal tree (./test.sh, -Werror) builds every file on its own, so a file that only
# compiles next to another still fails there.
# Timeouts are five times the normal ones (REFMAP_TEST_TIMEOUT_SCALE): nothing is excluded.
# ctest hands the factor to every test (tests/support/timeout_scale.hpp); it is also exported
# here, for a test binary not relinked since the tree was configured with another factor.
timeout_scale=5
configure_and_build() {
  local dir=$1 flags=$2 test_options=${3:-}
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREFMAP_WERROR=OFF \
    -DREFMAP_TEST_COMPILE_OPTIONS="$test_options" \
    -DREFMAP_BUILD_BENCH=OFF -DREFMAP_BUILD_FUZZ=OFF -DREFMAP_TEST_TIMEOUT_SCALE=$timeout_scale "${launcher[@]}" \
    -DCMAKE_UNITY_BUILD=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags"
  local t0
  t0=$(date +%s)
  rm -f "$dir/.sanitize-built"
  cmake --build "$dir" -j"$jobs"
  touch "$dir/.sanitize-built"
  echo "sanitize.sh: $dir built in $(($(date +%s) - t0)) s"
}

# tree_ready DIR: waits for the builder's stamp on DIR. The builder writes "done" or "failed"
# to the file REFMAP_SANITIZE_BUILDER names when it ends; ending without the stamp fails the run.
tree_ready() {
  local dir=$1 t0
  t0=$(date +%s)
  until [ -e "$dir/.sanitize-built" ]; do
    if [ -s "$builder" ] && [ ! -e "$dir/.sanitize-built" ]; then
      echo "sanitize.sh: the builder ended ($(cat "$builder")) without building $dir" >&2
      exit 1
    fi
    sleep 5
  done
  echo "sanitize.sh: $dir ready (waited $(($(date +%s) - t0)) s for the builder)"
}

# run_suite DIR [CTEST ARGS]: ctest in DIR, then any sanitizer report in $reports fails it.
# A failure also leaves a short summary in DIR/failure-summary.txt, printed again at the end.
run_suite() {
  local dir=$1 t1 status=0
  shift
  t1=$(date +%s)
  (cd "$dir" && REFMAP_TEST_TIMEOUT_SCALE=$timeout_scale ctest --output-on-failure -j"$jobs" "$@") || status=$?
  echo "sanitize.sh: $dir suite ran in $(($(date +%s) - t1)) s (ctest status $status)"
  if compgen -G "$reports/*" >/dev/null; then
    echo "sanitize.sh: sanitizer reports in $reports:" >&2
    cat "$reports"/* >&2
    status=1
  fi
  rm -f "$dir/failure-summary.txt"
  [ "$status" -eq 0 ] || failure_summary "$dir" >"$dir/failure-summary.txt"
  return "$status"
}

# failure_summary DIR: what failed in DIR's last suite, short enough for the tail of a CI log
# (the full output is further up): each failed test with the end of its output, and the head
# of each sanitizer report.
failure_summary() {
  local dir=$1 name report
  echo "=== $dir: failed tests ==="
  if [ -s "$dir/Testing/Temporary/LastTestsFailed.log" ]; then
    while IFS=: read -r _ name; do
      echo "--- $name (end of its output)"
      awk -v name="$name" '$0 ~ "Testing: " name "$" { inside = 1; n = 0; next }
        inside && /^<end of output>/ { inside = 0 }
        inside { lines[n++ % 25] = $0 }
        END { for (i = (n > 25 ? n - 25 : 0); i < n; i++) print lines[i % 25] }' \
        "$dir/Testing/Temporary/LastTest.log"
    done <"$dir/Testing/Temporary/LastTestsFailed.log"
  else
    echo "(none: the failure is a sanitizer report)"
  fi
  for report in "$reports"/*; do
    [ -e "$report" ] || continue
    echo "--- report $(basename "$report") (head)"
    head -40 "$report"
  done
}

# reports_dir DIR [keep]: the folder for the sanitizers' log_path, emptied unless "keep" (a tree
# built by the builder: its reports from discovery count). The options are set before the
# build: gtest_discover_tests runs every test binary at build time.
reports_dir() {
  reports=$PWD/$1/sanitizer-reports
  [ "${2:-}" = keep ] || rm -rf "$reports"
  mkdir -p "$reports"
}

tsan_flags="-fsanitize=thread -Wno-tsan"
tsan_single_threaded='^Carmen\.IntelLabRelativeMotionErrors$'
# EIGEN_MALLOC_ALREADY_ALIGNED=1: Eigen turns its "glibc's malloc is aligned" rule off under
# __SANITIZE_ADDRESS__ and then frees with handmade_aligned_free(), which reads a header its own
# malloc wrote; Debian's PCL libraries are not built with ASan, so a vector PCL allocated with
# plain malloc (libpcl_segmentation's SAC coefficients) and freed in refmap's code read 8 bytes
# before the block (12 reports in the 3D tests, Dec 24). Both sides then take the glibc path,
# as in the normal build (x86-64 malloc and ASan's are 16-byte aligned, Eigen's default here).
asan_flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
# UBSan instruments the product (libraries and binaries, which the tests drive and start), not
# the test files: those are half the tree's objects and instantiate Boost.Beast, Asio and
# GoogleTest, where UBSan doubled the compile (api_server_test.cpp: 81.7 s of CPU with it,
# 37.9 s with ASan alone). ASan stays on everywhere.
asan_test_options="-fno-sanitize=undefined"
use_tsan() {
  reports_dir build-tsan "${1:-}"
  # scripts/tsan.supp: documented false positives of third-party code (each with its reason).
  export TSAN_OPTIONS="halt_on_error=1 abort_on_error=1 second_deadlock_stack=1 log_path=$reports/tsan suppressions=$PWD/scripts/tsan.supp"
}
use_asan() {
  reports_dir build-asan "${1:-}"
  export ASAN_OPTIONS="halt_on_error=1 abort_on_error=1 detect_leaks=1 strict_string_checks=1 log_path=$reports/asan"
  export UBSAN_OPTIONS="halt_on_error=1 print_stacktrace=1 log_path=$reports/ubsan"
}

asan_build_pid=""
asan_build_log=$PWD/build-asan.log
wants_asan=false
for step in "${steps[@]}"; do [ "$step" = asan ] && wants_asan=true; done

if $build_only; then
  for step in "${steps[@]}"; do
    case $step in
      tsan) use_tsan && configure_and_build build-tsan "$tsan_flags" ;;
      asan) use_asan && configure_and_build build-asan "$asan_flags" "$asan_test_options" ;;
      fuzz) ;;  # built by ./test.sh in the normal tree
      *)
        echo "sanitize.sh: unknown step '$step' (tsan, asan, fuzz)" >&2
        exit 2
        ;;
    esac
  done
  echo "sanitize.sh: built (${steps[*]})"
  exit 0
fi

# A failing step fails the run at the end; the later steps still run, so one run reports all.
failed_steps=()
step_failed() { failed_steps+=("$step"); }

for step in "${steps[@]}"; do
  start=$(date +%s)
  case $step in
    tsan)
      # -Wno-tsan: GCC warns on every use of Boost.Asio's std_fenced_block that TSan does not
      # model std::atomic_thread_fence; refmap's own code uses no fence.
      if [ -n "$builder" ]; then
        use_tsan keep
        tree_ready build-tsan
      else
        use_tsan
        configure_and_build build-tsan "$tsan_flags"
      fi
      if $wants_asan && [ -z "$builder" ]; then
        echo "sanitize.sh: building build-asan (nice 19, log $asan_build_log) while the TSan suite runs"
        # The subshell lowers its own priority; the compilers it starts inherit it.
        (use_asan && renice -n 19 -p "$BASHPID" >/dev/null &&
          configure_and_build build-asan "$asan_flags" "$asan_test_options") >"$asan_build_log" 2>&1 &
        asan_build_pid=$!
      fi
      # The one test left out of the TSan tree (and only of it): Carmen.IntelLabRelativeMotionErrors
      # runs the 2D SLAM over the whole Intel log on the test's own thread, with no other
      # thread, so ThreadSanitizer has nothing to check in it; it takes 18 s in the normal tree
      # and more than its 600 s under TSan. It runs in the normal and the ASan + UBSan trees.
      echo "sanitize.sh: left out of the TSan suite (single-threaded): $tsan_single_threaded"
      run_suite build-tsan -E "$tsan_single_threaded" || step_failed
      ;;
    asan)
      if [ -n "$asan_build_pid" ]; then
        if ! wait "$asan_build_pid"; then
          tail -50 "$asan_build_log" >&2
          echo "sanitize.sh: build-asan failed (log $asan_build_log)" >&2
          exit 1
        fi
        tail -1 "$asan_build_log"
        use_asan keep
      elif [ -n "$builder" ]; then
        use_asan keep
        tree_ready build-asan
      else
        use_asan
        configure_and_build build-asan "$asan_flags" "$asan_test_options"
      fi
      run_suite build-asan || step_failed
      ;;
    fuzz)
      # The fuzz targets carry libFuzzer + ASan + UBSan themselves (tools/fuzz/CMakeLists.txt);
      # each runs for fuzz_seconds from its seeds and the real captures.
      build=${REFMAP_BUILD_DIR:-build}
      cmake --build "$build" -j"$jobs" --target scip_parser_fuzz ubh_parser_fuzz
      tools/fuzz/run_fuzz.sh "$build/bin/scip_parser_fuzz" ../shared tools/fuzz/seeds -1 '*.raw' "$fuzz_seconds" || step_failed
      tools/fuzz/run_fuzz.sh "$build/bin/ubh_parser_fuzz" ../shared tools/fuzz/seeds_ubh -1 '*.ubh' "$fuzz_seconds" || step_failed
      ;;
    *)
      echo "sanitize.sh: unknown step '$step' (tsan, asan, fuzz)" >&2
      exit 2
      ;;
  esac
  echo "sanitize.sh: $step ended in $(($(date +%s) - start)) s"
done
if [ ${#failed_steps[@]} -gt 0 ]; then
  for step in "${failed_steps[@]}"; do
    [ -s "build-$step/failure-summary.txt" ] && cat "build-$step/failure-summary.txt" >&2
  done
  echo "sanitize.sh: failed: ${failed_steps[*]}" >&2
  exit 1
fi
echo "sanitize.sh: passed (${steps[*]})"
