#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (ctest: GoogleTest suites,
# the bounded fuzz run, tool tests).
set -euo pipefail
cd "$(dirname "$0")"
./scripts/install-deps.sh
./scripts/build.sh
cd "${REFMAP_BUILD_DIR:-build}"
ctest --output-on-failure -j"$(nproc)" --timeout 600
