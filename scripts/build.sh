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
# Prefix /usr: the tree installs (cmake --install) and packages (--target package, a .deb) as
# Debian lays a package out: /usr/bin, /etc/refmap, /lib/systemd/system (docs/packaging.md).
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr -DREFMAP_WERROR=ON \
  "${launcher[@]}" "$@"
cmake --build "$build_dir" -j"$jobs"
