#!/usr/bin/env bash
# Installs the Debian 12 packages refmap needs, only those that are missing.
# Safe to run repeatedly; needs root (or sudo) when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git ccache
  clang libclang-rt-14-dev            # libFuzzer + sanitizers for the parser fuzz target
  libboost-dev libboost-program-options-dev
  libeigen3-dev libyaml-cpp-dev libspdlog-dev nlohmann-json3-dev libsystemd-dev
  zlib1g-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liboctomap-dev libpcl-dev           # the 3D path (issue 7): OctoMap map, PCL filters
  jq                                  # scripts/evaluate-carmen.sh: the table from refmap-eval --json
  chromium                            # the live page's test in a real browser (docs/page.md)
  dpkg-dev file                       # CPack's Debian package: dpkg-shlibdeps, file (docs/packaging.md)
  systemd                             # systemd-analyze verify of the unit (scripts/test-package.sh)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The npm packages the tests run against (tests/node/: Foxglove's reference client, the MCAP
# reader), after the Debian packages.
node_deps="$(dirname "$0")/install-node-deps.sh"

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exec "$node_deps"
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
exec "$node_deps"
