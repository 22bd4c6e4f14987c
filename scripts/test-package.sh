#!/usr/bin/env bash
# Builds the Debian package (cmake --build BUILD --target package), installs it into this machine
# with dpkg, checks the installed refmapd (--version from /usr/bin, the project's version) and the
# installed unit (systemd-analyze verify), then removes the package again, also when a check fails.
# Needs root or sudo (as scripts/install-deps.sh). docs/packaging.md.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${REFMAP_BUILD_DIR:-build}

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "test-package: need root or sudo for dpkg -i" >&2; exit 1; }
  SUDO=sudo
fi
# One run at a time on this machine (the install is machine-wide).
exec 9>"${TMPDIR:-/tmp}/refmap-test-package.lock"
flock 9
# The machine's own refmap, if any, is left alone: no package, no files where it would go.
if dpkg-query -W -f='${Status}' refmap 2>/dev/null | grep -q "installed"; then
  echo "test-package: a refmap package is on this machine already; not touching it" >&2
  exit 1
fi
for f in /usr/bin/refmapd /etc/refmap /lib/systemd/system/refmapd.service /usr/lib/systemd/system/refmapd.service; do
  if [ -e "$f" ]; then
    echo "test-package: $f exists (an install outside dpkg?); not installing over it" >&2
    exit 1
  fi
done

cmake --build "$build_dir" --target package -j"${REFMAP_JOBS:-$(nproc)}"
version=$(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$build_dir/CMakeCache.txt")
deb=$(ls -t "$build_dir"/refmap_"$version"_*.deb | head -n1)
echo "test-package: $deb"
dpkg-deb --info "$deb"

cleanup() { $SUDO dpkg --purge refmap >/dev/null || true; }
trap cleanup EXIT
$SUDO dpkg -i "$deb"

fail() { echo "test-package: FAIL: $*" >&2; exit 1; }

# The binaries from /usr/bin, each with the package's version.
for program in refmapd refmap-sim refmap-eval refmap-capture refmap-scip-dump refmap-pull; do
  [ -x "/usr/bin/$program" ] || fail "/usr/bin/$program is not installed"
  line=$("/usr/bin/$program" --version)
  case "$line" in
    "$program $version "*) echo "test-package: $line" ;;
    *) fail "/usr/bin/$program --version printed '$line', expected $program $version" ;;
  esac
done

# The configuration is a conffile; docs and scenes are where docs/packaging.md says.
grep -qx /etc/refmap/refmap.yaml /var/lib/dpkg/info/refmap.conffiles || fail "refmap.yaml is not a conffile"
cmp -s /etc/refmap/refmap.yaml config/refmap.yaml || fail "/etc/refmap/refmap.yaml differs from config/refmap.yaml"
[ -f /usr/share/doc/refmap/service.md ] || fail "no /usr/share/doc/refmap/service.md"
[ -f /usr/share/refmap/scenes/corridor-glass.yaml ] || fail "no bundled scenes in /usr/share/refmap/scenes"
# The installed refmapd reads the installed configuration as it is.
/usr/bin/refmapd --config /etc/refmap/refmap.yaml --print-config >/dev/null || fail "refmapd rejects /etc/refmap/refmap.yaml"

# The unit: where systemd looks, ExecStart= naming the installed binary, accepted by systemd.
unit=$(dpkg -L refmap | grep '/systemd/system/refmapd\.service$') || fail "the package has no refmapd.service"
echo "test-package: unit $unit"
grep -q '^ExecStart=/usr/bin/refmapd ' "$unit" || fail "ExecStart= of $unit does not name /usr/bin/refmapd"
# systemd-analyze verify loads the unit file offline (no running systemd is needed); it checks
# the directives and that ExecStart='s binary exists. Its exit status and its output both count:
# a warning is a failure too.
if ! out=$(systemd-analyze verify --man=no "$unit" 2>&1) || [ -n "$out" ]; then
  fail "systemd-analyze verify $unit: $out"
fi
echo "test-package: systemd-analyze verify $unit: clean"

trap - EXIT
$SUDO dpkg --purge refmap
if dpkg-query -W -f='${Status}' refmap 2>/dev/null | grep -q "install ok installed"; then
  fail "refmap is still installed after dpkg --purge"
fi
for f in /usr/bin/refmapd "$unit" /etc/refmap/refmap.yaml /usr/share/doc/refmap; do
  [ ! -e "$f" ] || fail "$f is left after dpkg --purge"
done
echo "test-package: PASS (installed, checked, purged)"
