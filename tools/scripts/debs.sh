#!/usr/bin/env bash
# debs.sh: Debian packages of another architecture, fetched and unpacked without installing
# anything on this machine. Shared by tools/scripts/arm64-sysroot.sh (the cross build's
# sysroot) and tests/vm/board-vm.sh (the root of the arm64 guest that installs the package).
#
#   debs.sh download --arch ARCH --dest DIR PACKAGE...
#       Resolves the packages' dependency closure for ARCH against an EMPTY package database
#       (exactly what a fresh machine of that architecture would have to install, Essential
#       packages only where named or depended on) and downloads every .deb of it into DIR
#       (apt-get --download-only --no-install-recommends; the log in DIR/.apt/apt.log). Needs
#       the architecture's package lists: dpkg --add-architecture ARCH && apt-get update.
#   debs.sh unpack --root DIR [--list-prefix P] [--skip REGEX] DEB...
#       Unpacks each .deb into DIR (dpkg-deb -x) and records it as installed in
#       DIR/var/lib/dpkg (created if missing, appended to otherwise): its control stanza in
#       status, its file list in info/<name>.list (each path prefixed with P: the sysroot
#       passes its own path, so that dpkg-query --search and dpkg-shlibdeps --admindir find the
#       libraries where they are; a guest root passes nothing), its shlibs and symbols files.
#       Packages whose name matches REGEX are neither unpacked nor recorded. No maintainer
#       script runs. Prints the number of packages unpacked.
#
# Exit status: 0 done, 1 apt-get or dpkg-deb failed (its output on stderr), 2 usage.
set -euo pipefail

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
usage_error() { echo "debs.sh: $*" >&2; echo "try: $0 --help" >&2; exit 2; }
need() { [[ $# -ge 2 && -n $2 ]] || usage_error "$1 needs a value"; }

download() {
  local arch="" dest=""
  while (($#)); do
    case $1 in
      --arch) need "$@"; arch=$2; shift 2 ;;
      --dest) need "$@"; dest=$2; shift 2 ;;
      --) shift; break ;;
      -*) usage_error "download: unknown option $1" ;;
      *) break ;;
    esac
  done
  [[ -n $arch && -n $dest && $# -gt 0 ]] || usage_error "download needs --arch, --dest and packages"
  mkdir -p "$dest"
  dest=$(cd "$dest" && pwd)
  local work=$dest/.apt
  rm -rf "$work"
  mkdir -p "$work/cache/archives/partial"
  : >"$work/status"
  apt-get -q -o Dir::State::status="$work/status" -o APT::Architecture="$arch" \
    -o APT::Architectures::="$arch" -o Dir::Cache="$work/cache" -o Debug::NoLocking=1 \
    -o Dir::Cache::archives="$dest" \
    --download-only --no-install-recommends -y install "$@" >"$work/apt.log" 2>&1 ||
    { cat "$work/apt.log" >&2; echo "debs.sh: apt-get could not resolve or download $*" >&2; exit 1; }
  rm -rf "$dest/partial"
}

unpack() {
  local root="" prefix="" skip='^$'
  while (($#)); do
    case $1 in
      --root) need "$@"; root=$2; shift 2 ;;
      --list-prefix) need "$@"; prefix=$2; shift 2 ;;
      --skip) need "$@"; skip=$2; shift 2 ;;
      --) shift; break ;;
      -*) usage_error "unpack: unknown option $1" ;;
      *) break ;;
    esac
  done
  [[ -n $root ]] || usage_error "unpack needs --root"
  local admin=$root/var/lib/dpkg
  mkdir -p "$admin/info" "$admin/updates" "$admin/triggers"
  [[ -f $admin/status ]] || : >"$admin/status"
  [[ -f $admin/available ]] || : >"$admin/available"
  # The info directory's layout: 1 = multiarch names ("libc6:arm64.list" for Multi-Arch: same
  # packages); without it dpkg looks for the old names and finds no files of those packages.
  echo 1 >"$admin/info/format"
  local deb pkg arch ma name ctl f n=0
  for deb in "$@"; do
    pkg=$(dpkg-deb -f "$deb" Package)
    [[ $pkg =~ $skip ]] && continue
    arch=$(dpkg-deb -f "$deb" Architecture)
    ma=$(dpkg-deb -f "$deb" Multi-Arch)
    dpkg-deb -x "$deb" "$root"
    name=$pkg
    [[ $ma == same ]] && name="$pkg:$arch"
    { dpkg-deb -f "$deb"; echo "Status: install ok installed"; echo; } >>"$admin/status"
    dpkg-deb --fsys-tarfile "$deb" | tar -t | sed -e 's|^\./|/|' -e 's|/$||' | grep -v '^/*$' |
      sed "s|^|$prefix|" >"$admin/info/$name.list"
    ctl=$(mktemp -d)
    dpkg-deb -e "$deb" "$ctl"
    for f in shlibs symbols; do
      if [[ -f $ctl/$f ]]; then cp "$ctl/$f" "$admin/info/$name.$f"; fi
    done
    rm -rf "$ctl"
    n=$((n + 1))
  done
  echo "$n"
}

case ${1:-} in
  -h | --help) usage; exit 0 ;;
  download) shift; download "$@" ;;
  unpack) shift; unpack "$@" ;;
  *) usage_error "first argument: download or unpack" ;;
esac
