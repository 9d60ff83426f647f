#!/usr/bin/env bash
# Builds the arm64 sysroot the aarch64 presets compile and link against, from Debian 12's own
# arm64 packages, without installing any of them on this machine:
#
#   tools/scripts/arm64-sysroot.sh <dir>      (tools/quickstart board calls it; idempotent)
#
# Why not `apt-get install liblcm-dev:arm64` (multiarch proper): Debian's LCM packages
# (liblcm1, liblcm-dev, liblcm-bin) are not "Multi-Arch: same", so installing the arm64 ones
# removes this machine's own amd64 LCM and with it every native build. So apt resolves the
# dependency closure of the -dev packages against an empty package database for arm64
# (exactly what a fresh board would need), downloads it into <dir>/debs, and dpkg-deb unpacks
# each package into <dir>. Needs `dpkg --add-architecture arm64 && apt-get update` once (for
# the arm64 package lists); quickstart board does that.
#
# Besides the files, <dir>/var/lib/dpkg is a dpkg database of what was unpacked (status, file
# lists, shlibs and symbols files), with the file lists under <dir>: dpkg-shlibdeps
# --admindir=<dir>/var/lib/dpkg -l<dir>/... then derives the arm64 package's Depends from the
# arm64 libraries' own symbols files, as a native build would (tools/cmake/deb.cmake).
#
# Header-only libraries come from this machine (the issue's "Eigen, CLI11 and nlohmann-json from
# the host"): their installed files are linked into <dir>, so the cross build finds everything
# under <dir> and never searches the host's /usr/include (whose x86-64 C headers would break
# it).
set -euo pipefail
dir=${1:?usage: arm64-sysroot.sh <dir>}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

# What is compiled against (and their runtime libraries, for qemu-user and dpkg-shlibdeps).
packages=(liblcm-dev libtomlplusplus-dev libglib2.0-dev libgtest-dev liblcm-java libsodium-dev
          libc6 libstdc++6 libgcc-s1)
# Header-only, from the host (their -dev packages are "Architecture: all").
host_packages=(libeigen3-dev libcli11-dev nlohmann-json3-dev)
# Not unpacked: the C library's own headers and tools (the cross compiler brings its matching
# copy in /usr/aarch64-linux-gnu; two copies of libc's headers on the path would mix), and the
# Python and dpkg runtimes glib's tools pull in.
skip_re='^(libc6-dev|linux-libc-dev|libcrypt-dev|libnsl-dev|libtirpc-dev|rpcsvc-proto|libc-dev-bin|python3.*|libpython3.*|dpkg|tar|media-types|readline-common)$'

stamp="$dir/.complete"
want="packages: ${packages[*]} | host: ${host_packages[*]} | skip: $skip_re"
if [[ -f $stamp && $(cat "$stamp") == "$want" ]]; then
  echo "arm64-sysroot: $dir is up to date"
  exit 0
fi

if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "arm64-sysroot: the arm64 package lists are missing: run" >&2
  echo "  dpkg --add-architecture arm64 && apt-get update" >&2
  echo "(or tools/quickstart board, which does it)" >&2
  exit 2
fi
for p in "${host_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    { echo "arm64-sysroot: the host package $p is not installed (apt-get install $p)" >&2; exit 2; }
done

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
echo "arm64-sysroot: resolving ${packages[*]} for arm64 (against an empty package database)"
bash "$here/debs.sh" download --arch arm64 --dest "$dir/debs" "${packages[@]}"

# A fresh dpkg database of what is unpacked, its file lists as paths under $dir.
rm -rf "$dir/var/lib/dpkg"
n=$(bash "$here/debs.sh" unpack --root "$dir" --list-prefix "$dir" --skip "$skip_re" \
      "$dir"/debs/*.deb)

# Absolute links inside the packages (libfoo.so -> /lib/aarch64-linux-gnu/libfoo.so.1) point
# into this machine's root; make them relative, inside the sysroot.
while IFS= read -r -d '' link; do
  target=$(readlink "$link")
  ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$dir$target")" "$link"
done < <(find "$dir" -path "$dir/debs" -prune -o -type l -lname '/*' -print0)

# Debian 12 is merged-/usr: /lib is /usr/lib. The packages still ship some files under /lib
# (the dynamic loader's /lib/ld-linux-aarch64.so.1); both trees stay, and both are searched.

# The host's header-only libraries, linked in file by file.
for p in "${host_packages[@]}"; do
  while IFS= read -r f; do
    [[ -f $f && ! -L $f ]] || continue
    mkdir -p "$dir$(dirname "$f")"
    ln -sfn "$f" "$dir$f"
  done < <(dpkg -L "$p")
done

echo "$want" >"$stamp"
echo "arm64-sysroot: $n arm64 packages unpacked into $dir ($(du -sh --exclude=debs "$dir" | cut -f1)), host headers of ${host_packages[*]} linked"
