#!/usr/bin/env bash
# Installs the npm packages refmap's tests run against (tests/node/package.json, exact versions
# in its package-lock.json) into tests/node/node_modules: the Foxglove WebSocket protocol's
# reference client, the MCAP reader, Foxglove's schemas. Skips the install when node_modules
# already matches the lock file. Installs Debian's nodejs and npm when
# there is no npm.
set -euo pipefail
cd "$(dirname "$0")/../tests/node"
if ! command -v npm >/dev/null; then
  echo "install-node-deps: installing Debian's nodejs and npm"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install-node-deps: need root or sudo to install nodejs npm" >&2; exit 1; }
    SUDO=sudo
  fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends nodejs npm
fi
stamp=node_modules/.refmap-lock
if [ -f "$stamp" ] && cmp -s package-lock.json "$stamp"; then
  echo "install-node-deps: tests/node/node_modules is up to date"
  exit 0
fi
npm ci --no-audit --no-fund --loglevel=error
cp package-lock.json "$stamp"
echo "install-node-deps: done"
