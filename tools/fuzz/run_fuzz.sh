#!/usr/bin/env bash
# Bounded fuzz run: seeds a corpus from the real captures (when ../shared is there) and from
# the bundled seeds, then runs a fixed number of inputs (-1: no limit) with a fixed seed, for
# at most a given time. ctest runs it by inputs; scripts/sanitize.sh by time.
# Usage: run_fuzz.sh FUZZER SHARED_DIR SEEDS_DIR [RUNS=300000] [PATTERN=*.raw] [SECONDS=90]
set -euo pipefail
fuzzer=$1; shared=$2; seeds=$3; runs=${4:-300000}; pattern=${5:-*.raw}; seconds=${6:-90}
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
cp "$seeds"/* "$corpus"/ 2>/dev/null || true
if [ -d "$shared/captures" ]; then
  for f in "$shared"/captures/$pattern; do cp "$f" "$corpus/"; done
else
  echo "run_fuzz: $shared/captures not present: fuzzing from the bundled seeds only"
fi
log=$corpus/fuzz.log
status=0
"$fuzzer" -seed=1 -runs="$runs" -max_total_time="$seconds" -max_len=16384 -print_final_stats=1 \
  "$corpus" >"$log" 2>&1 || status=$?
if [ "$status" -ne 0 ]; then
  cat "$log"  # the whole report: the crash, its input's file name
  exit "$status"
fi
tail -n 12 "$log"
