#!/usr/bin/env bash
# Bounded fuzz run for ctest: seeds a corpus from the real captures (when ../shared is there)
# and from the bundled seeds, then runs a fixed number of inputs with a fixed seed.
set -euo pipefail
fuzzer=$1; shared=$2; seeds=$3; runs=${4:-300000}; pattern=${5:-*.raw}
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
cp "$seeds"/* "$corpus"/ 2>/dev/null || true
if [ -d "$shared/captures" ]; then
  for f in "$shared"/captures/$pattern; do cp "$f" "$corpus/"; done
else
  echo "run_fuzz: $shared/captures not present: fuzzing from the bundled seeds only"
fi
"$fuzzer" -seed=1 -runs="$runs" -max_total_time=90 -max_len=16384 -print_final_stats=1 \
  "$corpus" 2>&1 | tail -n 12
