#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (ctest: GoogleTest suites,
# the bounded fuzz run, tool tests), then the Debian package's test: build it, dpkg -i it, check
# the installed binaries and unit, remove it (scripts/test-package.sh, docs/packaging.md).
set -euo pipefail
cd "$(dirname "$0")"
./scripts/install-deps.sh
./scripts/build.sh
(cd "${REFMAP_BUILD_DIR:-build}" && ctest --output-on-failure -j"$(nproc)" --timeout 600)
./scripts/test-package.sh
