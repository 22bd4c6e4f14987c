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
# REFMAP_DEBUG_INFO: the debug information of the RelWithDebInfo build, -g (CMake's default,
# all of it for gdb) unless set; .ci/run sets -g1 (line tables: backtraces and sanitizer reports
# keep file and line), which compiles the Boost.Beast files in about three quarters of the time
# (tests/daemon/http/api_server_test.cpp: 28.7 s of CPU against 39.0 s).
flags=()
if [ -n "${REFMAP_DEBUG_INFO:-}" ]; then
  flags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 $REFMAP_DEBUG_INFO -DNDEBUG"
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 $REFMAP_DEBUG_INFO -DNDEBUG")
fi
# Prefix /usr: the tree installs (cmake --install) and packages (--target package, a .deb) as
# Debian lays a package out: /usr/bin, /etc/refmap, /lib/systemd/system (docs/packaging.md).
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr -DREFMAP_WERROR=ON \
  "${launcher[@]}" "${flags[@]}" "$@"
cmake --build "$build_dir" -j"$jobs"
