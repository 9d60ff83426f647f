#!/usr/bin/env bash
# Makes the lqdg-fw Debian package from a configured and built CMake tree (docs/firmware.md
# "On the board"):
#
#   tools/scripts/make-deb.sh <build dir> <output dir>
#
#   build/release  -> <output dir>/lqdg-fw_<version>_amd64.deb   (this machine's architecture)
#   build/aarch64-release -> <output dir>/lqdg-fw_<version>_arm64.deb (the arm64 sysroot's
#                     dpkg database gives the Depends, as on a native build)
#
# Why dpkg-deb from this script, not CPack or a debian/ directory: the package is the output of
# `cmake --install` (one list of what is installed, the CMake install rules) plus the control
# files of firmware/package/; the arm64 package's Depends must come from the arm64 libraries'
# symbols files in the sysroot (dpkg-shlibdeps --admindir), which CPack cannot be told; and a
# debian/ directory would mean dpkg-buildpackage building the tree a second time, with
# debhelper's own cross-build set-up, where the presets already build it.
#
# What it does: cmake --install into a staging root (prefix /usr: the binaries look for
# /etc/lqdg/rig.toml), strips the programs, refuses if any staged file still contains the
# source or build directory's path, declares every file under /etc a conffile (an upgrade
# keeps the user's edits), writes Depends with dpkg-shlibdeps, md5sums, and builds the .deb.
# Prints the package's path on stdout (the last line).
#
# Exit codes: 0 made, 1 a step failed (message on stderr), 2 usage or a build tree that
# cannot be packaged (not configured with the prefix /usr, not built).
set -euo pipefail
umask 022

usage() {
  sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '/^set -euo/d' -e 's/^# \{0,1\}//'
}
if [[ ${1:-} == -h || ${1:-} == --help ]]; then
  usage
  exit 0
fi
if (($# != 2)); then
  usage >&2
  exit 2
fi
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$1
out=$2
fail() { echo "make-deb: $*" >&2; exit "${code:-1}"; }

[[ -f $build/CMakeCache.txt ]] || code=2 fail "$build is not a configured CMake build tree"
build=$(cd "$build" && pwd)
cache() {  # cache <variable>: its value in the build's CMakeCache.txt
  sed -n "s/^$1:[A-Z]*=//p" "$build/CMakeCache.txt" | head -n1
}
prefix=$(cache CMAKE_INSTALL_PREFIX)
[[ $prefix == /usr ]] ||
  code=2 fail "$build was configured with CMAKE_INSTALL_PREFIX=$prefix; the package needs /usr (the presets set it)"
version=$(cache CMAKE_PROJECT_VERSION)
[[ -n $version ]] || fail "no CMAKE_PROJECT_VERSION in $build/CMakeCache.txt"
sysroot=$(cache LQDG_TARGET_SYSROOT)
compiler=$(cache CMAKE_CXX_COMPILER)
case $("$compiler" -dumpmachine) in
  x86_64-*) arch=amd64 ;;
  aarch64-*) arch=arm64 ;;
  *) code=2 fail "no Debian architecture known for the compiler $compiler ($("$compiler" -dumpmachine))" ;;
esac
triple=$("$compiler" -dumpmachine)
if [[ $arch != $(dpkg --print-architecture) ]]; then
  [[ -n $sysroot && -d $sysroot/var/lib/dpkg ]] ||
    code=2 fail "a $arch package needs the $arch sysroot's dpkg database (LQDG_TARGET_SYSROOT; tools/scripts/arm64-sysroot.sh)"
  strip=$triple-strip
else
  strip=strip
fi
for t in dpkg-deb dpkg-shlibdeps "$strip"; do
  command -v "$t" >/dev/null || code=2 fail "$t is missing (apt-get install dpkg-dev binutils)"
done

mkdir -p "$out"
out=$(cd "$out" && pwd)
work=$(mktemp -d "$out/.make-deb.XXXXXX")
trap 'rm -rf "$work"' EXIT
stage=$work/root
echo "make-deb: cmake --install $build (prefix /usr) into a staging root" >&2
DESTDIR=$stage cmake --install "$build" >"$work/install.log" 2>&1 ||
  { cat "$work/install.log" >&2; code=2 fail "cmake --install failed (is $build built?)"; }

# The programs: stripped (the debug information is the build tree's), checked for build paths.
[[ -d $stage/usr/bin ]] || fail "nothing was installed into /usr/bin"
progs=()
for f in "$stage"/usr/bin/*; do
  "$strip" --strip-unneeded --remove-section=.comment --remove-section=.note "$f"
  progs+=("$f")
done
for p in "$src" "$build"; do
  if hits=$(grep -rlaF -- "$p" "$stage"); then
    fail "the staged files still contain the build machine's path $p: ${hits//$stage/}"
  fi
done

# Docs: the copyright file and the changelog Debian requires, beside what the install rules
# put there; lintian's overrides, each with its reason (firmware/package/lintian-overrides).
# The maintainer: LQDG_DEB_MAINTAINER, else the project's placeholder (it has no public
# address yet; lintian's bogus-mail-host is overridden for it).
maintainer=${LQDG_DEB_MAINTAINER:-lqdg developers <lqdg@localhost>}
doc=$stage/usr/share/doc/lqdg-fw
mkdir -p "$doc" "$stage/usr/share/lintian/overrides"
install -m 0644 "$src/firmware/package/copyright" "$doc/copyright"
install -m 0644 "$src/firmware/package/lintian-overrides" "$stage/usr/share/lintian/overrides/lqdg-fw"
revision=$(sed -n 's/^#define LQDG_GIT_REVISION "\(.*\)"$/\1/p' "$build/src/generated/lqdg_build_info.hpp" 2>/dev/null)
{
  echo "lqdg ($version) unstable; urgency=medium"
  echo
  echo "  * Built from the lqdg source tree, git ${revision:-unknown}."
  echo
  # the date of the source (the commit), not of the build, so a rebuild is the same package
  when=$(git -C "$src" log -1 --format=%cD 2>/dev/null || true)
  echo " -- $maintainer  ${when:-$(date -R)}"
} | gzip -9n >"$doc/changelog.gz"
chmod 0644 "$doc/changelog.gz"

# Control files.
ctl=$stage/DEBIAN
mkdir -p "$ctl"
for s in postinst prerm postrm; do
  install -m 0755 "$src/firmware/package/$s" "$ctl/$s"
done
(cd "$stage" && find etc -type f | sort | sed 's|^|/|') >"$ctl/conffiles"
[[ -s $ctl/conffiles ]] || fail "no file under /etc was installed (the rig configuration is missing)"

# Depends from the programs' shared libraries. dpkg-shlibdeps wants a debian/control naming the
# package; for arm64 it reads the sysroot's database and objdump for that architecture.
mkdir -p "$work/src/debian"
printf 'Source: lqdg\n\nPackage: lqdg-fw\nArchitecture: any\n' >"$work/src/debian/control"
shl=(-O "-e${progs[0]}")
for f in "${progs[@]:1}"; do shl+=("-e$f"); done
env_arch=()
if [[ $arch != $(dpkg --print-architecture) ]]; then
  shl+=("--admindir=$sysroot/var/lib/dpkg" "-l$sysroot/usr/lib/$triple" "-l$sysroot/lib/$triple")
  env_arch=(DEB_HOST_ARCH="$arch" DEB_HOST_GNU_TYPE="$triple" DEB_HOST_MULTIARCH="$triple")
fi
subst=$(cd "$work/src" && env "${env_arch[@]}" dpkg-shlibdeps "${shl[@]}" 2>"$work/shlibdeps.log") ||
  { cat "$work/shlibdeps.log" >&2; fail "dpkg-shlibdeps failed"; }
shlibs=$(sed -n 's/^shlibs:Depends=//p' <<<"$subst")
[[ -n $shlibs ]] || { cat "$work/shlibdeps.log" >&2; fail "dpkg-shlibdeps found no dependency"; }
# adduser: the postinst makes the system user with it; init-system-helpers: the prerm stops
# the unit with deb-systemd-invoke.
depends="adduser, init-system-helpers (>= 1.52), $shlibs"

size=$(du -sk --exclude=DEBIAN "$stage" | cut -f1)
cat >"$ctl/control" <<EOF
Package: lqdg-fw
Version: $version
Architecture: $arch
Maintainer: $maintainer
Installed-Size: $size
Depends: $depends
Recommends: iproute2
Suggests: can-utils, rt-tests, python3
Section: misc
Priority: optional
Description: LQIR-DG attitude flight controller for a 3-DoF quadrotor rig
 lqdg-fw flies the rig over SocketCAN (DroneCAN AHRS and ESCs) with a
 SCHED_FIFO control loop, takes operator commands and publishes telemetry
 over LCM. The package holds the firmware and its systemd units (run as the
 system user lqdg with only CAP_SYS_NICE and CAP_IPC_LOCK; lqdg-can@.service
 brings the CAN interface up), the rig configuration /etc/lqdg/rig.toml, the
 operator tool lqdg-cmd, lqdg-candump, lqdg-design, the rig simulator
 lqdg-rig-sim for bench tests, the flight recorder lqdg-log-record, the LCM
 types jar for lcm-spy and the LCM types for Python (import lqdg_lcm).
EOF
(cd "$stage" && find . -path ./DEBIAN -prune -o -type f -print | sed 's|^\./||' | sort |
  xargs -d '\n' md5sum) >"$ctl/md5sums"

deb=$out/lqdg-fw_${version}_$arch.deb
dpkg-deb --root-owner-group -Zxz --build "$stage" "$deb" >&2
echo "make-deb: $(basename "$deb"): Depends: $depends" >&2
echo "$deb"
