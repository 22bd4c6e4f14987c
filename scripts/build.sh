#!/usr/bin/env bash
# Configures and builds refmap into ./build (binaries in build/bin). Extra arguments go to cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${REFMAP_BUILD_DIR:-build}
jobs=${REFMAP_JOBS:-$(nproc)}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREFMAP_WERROR=ON "$@"
cmake --build "$build_dir" -j"$jobs"
