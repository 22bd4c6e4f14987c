#!/usr/bin/env bash
# Configures and builds refmap into ./build (binaries in build/bin). Extra arguments go to cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${REFMAP_BUILD_DIR:-build}
jobs=${REFMAP_JOBS:-$(nproc)}
launcher=()
if command -v ccache >/dev/null; then  # rebuilds of an unchanged file are free (CI on one machine)
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREFMAP_WERROR=ON "${launcher[@]}" "$@"
cmake --build "$build_dir" -j"$jobs"
