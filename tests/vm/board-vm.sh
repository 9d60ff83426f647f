#!/usr/bin/env bash
# board-vm.sh: the rig's board in the test bench: Debian's arm64 PREEMPT_RT kernel
# (linux-image-rt-arm64) under qemu-system-aarch64 (virt machine, cortex-a72, TCG) with the
# arm64 lqdg-fw package, in one of two modes:
#   timing (default)  the package unpacked into the guest's root, and tools/board-check run
#                     inside it: cyclictest beside lqdg-fw --sim-rig, same priority, same
#                     period, same duration (docs/firmware.md "Timing beside cyclictest").
#   --flight          a Debian root (dpkg, adduser, the package's Depends), vcan, and
#                     tests/vm/guest_board_flight.sh: the package installed with dpkg -i, the
#                     firmware started with the installed unit's ExecStart against the arm64
#                     lqdg-rig-sim, armed over LCM with the key the postinst made, level hold,
#                     a setpoint and the failsafe checked as vm_flight does on x86
#                     (docs/firmware.md "The board in the test bench").
#
# Usage:
#   tests/vm/board-vm.sh --cache DIR --sysroot DIR (--deb LQDG_FW_ARM64_DEB | --build DIR)
#                        [--flight] [--duration S] [--cpus N] [--timeout S] [--log FILE]
#
#   --cache DIR     the kernel, busybox, bash, rt-tests (and their libraries) as arm64 .debs,
#                   downloaded once with apt-get download (needs the arm64 package lists:
#                   dpkg --add-architecture arm64 && apt-get update)
#   --sysroot DIR   the arm64 sysroot (tools/scripts/arm64-sysroot.sh): the libraries the
#                   package's programs need
#   --deb FILE      the arm64 package (tools/scripts/make-deb.sh build/aarch64-release out)
#   --build DIR     or: an arm64 build tree to make the package from first (make-deb.sh)
#   --flight        the flight instead of the timing run (its packages go into DIR/flight-debs)
#   --duration S    board-check's --duration (default 30; not used by --flight)
#   --cpus N        guest CPUs (default 2)
#   --timeout S     wall-time limit for the VM (default 900)
#   --log FILE      the guest console (default DIR/board-vm.log)
#
# The initramfs: busybox (static) for /init and the tools board-check uses, bash, cyclictest,
# the package's files where dpkg would put them (/usr/bin/lqdg-fw, /etc/lqdg/rig.toml), and
# every shared library those programs need, found by their ELF NEEDED entries in the sysroot
# and the downloaded packages. The guest runs board-check and prints "LQDG-VM-RESULT <status>".
#
# With --flight the root is instead every package of the closure (tools/scripts/debs.sh
# download: dpkg, tar, coreutils, dash, perl-base, adduser, passwd, login, iproute2, libcap2-bin, busybox, bash and
# the package's Depends, resolved for arm64 against an empty database), unpacked and recorded
# as installed in the guest's dpkg database (their maintainer scripts do not run), merged /usr
# as on Debian 12, with the kernel's CAN modules and the package itself in /opt/lqdg.
#
# Exit status: the guest's: board-check's (0 within the goal, 1 over it, 3 a program failed),
# or the flight's (0 passed, 1 failed, 77 the emulated CPU did not keep real time); 1 when the
# guest printed no result (timeout, panic); 2 usage; 77 with "SKIP: ..." when
# qemu-system-aarch64, the cross objdump or the packages cannot be had.
set -euo pipefail

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
info() { echo "board-vm: $*" >&2; }
fail() { echo "board-vm: error: $*" >&2; exit 1; }
skip() { echo "SKIP: $*" >&2; exit 77; }
usage_error() { echo "board-vm: $*" >&2; echo "try: $0 --help" >&2; exit 2; }

cache="" sysroot="" deb="" build="" duration=30 cpus=2 timeout_s=900 log="" flight=0
need() { [[ $# -ge 2 && -n $2 ]] || usage_error "$1 needs a value"; }
while (($#)); do
  case $1 in
    -h | --help) usage; exit 0 ;;
    --cache) need "$@"; cache=$2; shift 2 ;;
    --sysroot) need "$@"; sysroot=$2; shift 2 ;;
    --deb) need "$@"; deb=$2; shift 2 ;;
    --build) need "$@"; build=$2; shift 2 ;;
    --flight) flight=1; shift ;;
    --duration) need "$@"; duration=$2; shift 2 ;;
    --cpus) need "$@"; cpus=$2; shift 2 ;;
    --timeout) need "$@"; timeout_s=$2; shift 2 ;;
    --log) need "$@"; log=$2; shift 2 ;;
    *) usage_error "unknown argument: $1" ;;
  esac
done
[[ -n $cache && -n $sysroot ]] || usage_error "--cache and --sysroot are required"
[[ -n $deb || -n $build ]] || usage_error "--deb or --build is required"
if [[ -n $build ]]; then
  mkdir -p "$cache/out"
  deb=$(bash "$(dirname "${BASH_SOURCE[0]}")/../../tools/scripts/make-deb.sh" "$build" "$cache/out" | tail -n1) ||
    fail "make-deb.sh $build failed"
fi
[[ $duration =~ ^[1-9][0-9]*$ ]] || usage_error "--duration must be a positive integer"
[[ $cpus =~ ^[1-8]$ ]] || usage_error "--cpus must be 1..8"
[[ $timeout_s =~ ^[1-9][0-9]*$ ]] || usage_error "--timeout must be a positive integer"
[[ -f $deb ]] || fail "no such package: $deb"
[[ $(dpkg-deb -f "$deb" Architecture) == arm64 ]] || fail "$deb is not an arm64 package"
[[ -d $sysroot/usr/lib/aarch64-linux-gnu ]] || fail "$sysroot is not an arm64 sysroot"

command -v qemu-system-aarch64 >/dev/null || skip "qemu-system-aarch64 is not installed (Debian package qemu-system-arm)"
objdump=aarch64-linux-gnu-objdump
command -v $objdump >/dev/null || skip "$objdump is not installed (binutils-aarch64-linux-gnu)"
for t in apt-get apt-cache dpkg-deb cpio gzip timeout; do
  command -v "$t" >/dev/null || skip "$t is not installed"
done
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
board_check=$here/../../tools/board-check
[[ -f $board_check ]] || fail "tools/board-check not found next to this script"

mkdir -p "$cache"
cache=$(cd "$cache" && pwd)
log=${log:-$cache/board-vm.log}

# --- the packages (arm64), once ------------------------------------------------------------
kpkg=$(apt-cache depends linux-image-rt-arm64:arm64 2>/dev/null |
  awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }') || true
[[ -n $kpkg ]] || skip "apt-cache names no package for linux-image-rt-arm64:arm64 (dpkg --add-architecture arm64 && apt-get update)"
kpkg=${kpkg%:arm64}
pkgs=("$kpkg" busybox-static bash libtinfo6 rt-tests libnuma1)
dl=$cache/debs
mkdir -p "$dl"
missing=()
for p in "${pkgs[@]}"; do
  compgen -G "$dl/${p}_*_arm64.deb" >/dev/null || missing+=("$p:arm64")
done
if ((${#missing[@]})); then
  info "downloading ${missing[*]}"
  (cd "$dl" && apt-get download -q "${missing[@]}") >"$cache/apt.log" 2>&1 ||
    { cat "$cache/apt.log" >&2; skip "apt-get download ${missing[*]} failed"; }
fi
deb_of() { compgen -G "$dl/${1}_*_arm64.deb" | head -n1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/lqdg-board-vm.XXXXXX")
trap 'rm -rf "$work"' EXIT
root=$work/root
x=$work/unpack
mkdir -p "$root"/{proc,sys,dev,tmp,root,etc,opt/lqdg} "$x"

# The kernel's CAN modules, in insertion order (vcan needs can-dev), for --flight.
kmods=(kernel/net/can/can.ko kernel/net/can/can-raw.ko kernel/drivers/net/can/dev/can-dev.ko
       kernel/drivers/net/can/vcan.ko)
patterns=('./boot/vmlinuz-*')
if ((flight)); then for m in "${kmods[@]}"; do patterns+=("*/modules/*/$m"); done; fi
dpkg-deb --fsys-tarfile "$(deb_of "$kpkg")" | tar -x -C "$x" --wildcards "${patterns[@]}"
vmlinuz=$(compgen -G "$x/boot/vmlinuz-*" | head -n1) || true
[[ -n $vmlinuz ]] || skip "no boot/vmlinuz-* in $(basename "$(deb_of "$kpkg")")"

# timing_root: busybox, bash, cyclictest, the package unpacked (dpkg-deb -x) and the libraries.
timing_root() {
  mkdir -p "$root"/{bin,sbin,usr/bin,usr/lib}
  local p
  for p in busybox-static bash libtinfo6 rt-tests libnuma1; do dpkg-deb -x "$(deb_of "$p")" "$x"; done
  # the package itself, as dpkg would lay it out; merged /usr (/lib -> usr/lib) as on Debian 12
  dpkg-deb -x "$deb" "$root"
  if [[ -d $root/lib ]]; then cp -a "$root/lib/." "$root/usr/lib/" && rm -rf "$root/lib"; fi
  ln -s usr/lib "$root/lib"

  cp "$x/bin/busybox" "$root/bin/busybox"
  cp "$x/bin/bash" "$root/bin/bash"
  cp "$x/usr/bin/cyclictest" "$root/usr/bin/cyclictest"
  cp "$board_check" "$root/opt/lqdg/board-check"

  # Shared libraries: NEEDED entries, resolved in the sysroot and the unpacked packages.
  libdirs=("$x/lib/aarch64-linux-gnu" "$x/usr/lib/aarch64-linux-gnu"
           "$sysroot/lib/aarch64-linux-gnu" "$sysroot/usr/lib/aarch64-linux-gnu")
  declare -gA done_libs=()
  local elf
  for elf in "$root/bin/bash" "$root/usr/bin/cyclictest" "$root"/usr/bin/lqdg-*; do
    add_libs "$elf"
  done
  # the dynamic loader at the path the programs name (/lib/ld-linux-aarch64.so.1)
  cp -L "$sysroot/lib/ld-linux-aarch64.so.1" "$root/usr/lib/ld-linux-aarch64.so.1" 2>/dev/null ||
    cp -L "$sysroot/usr/lib/ld-linux-aarch64.so.1" "$root/usr/lib/ld-linux-aarch64.so.1"
}
add_libs() {  # add_libs <elf>
  local lib d found
  while read -r lib; do
    [[ -n ${done_libs[$lib]:-} ]] && continue
    done_libs[$lib]=1
    found=""
    for d in "${libdirs[@]}"; do
      if [[ -e $d/$lib ]]; then found=$d/$lib; break; fi
    done
    [[ -n $found ]] || fail "$1 needs $lib, found neither in the sysroot nor the packages"
    mkdir -p "$root/usr/lib/aarch64-linux-gnu"
    cp -L "$found" "$root/usr/lib/aarch64-linux-gnu/$lib"
    add_libs "$found"
  done < <($objdump -p "$1" | awk '$1 == "NEEDED" { print $2 }')
}

# flight_root: a small Debian system. What dpkg -i, the postinst (adduser, getent,
# install-command-key.sh) and the flight need, and what the package depends on, resolved for
# arm64 against an empty database: the packages a fresh board would have to install.
flight_root() {
  local debs_sh=$here/../../tools/scripts/debs.sh
  local base=(dpkg tar libc-bin coreutils dash bash busybox-static perl-base adduser passwd login usr-is-merged
              init-system-helpers iproute2 libcap2-bin)
  local depends
  # the package's Depends, as names: alternatives reduced to the first, versions dropped
  depends=$(dpkg-deb -f "$deb" Depends | tr ',' '\n' |
    sed -e 's/|.*//' -e 's/(.*)//' -e 's/:any//' -e 's/[[:space:]]//g' | grep -v '^$' | sort -u)
  local want
  want="${base[*]} $(echo $depends)"
  local fdl=$cache/flight-debs
  if [[ ! -f $fdl/.want || $(cat "$fdl/.want") != "$want" ]]; then
    rm -rf "$fdl"
    info "resolving and downloading the guest's packages for arm64: $want"
    # shellcheck disable=SC2086
    bash "$debs_sh" download --arch arm64 --dest "$fdl" "${base[@]}" $depends >&2 ||
      skip "the guest's arm64 packages cannot be had (tools/scripts/debs.sh download; log in $fdl/.apt/apt.log)"
    echo "$want" >"$fdl/.want"
  fi
  local n
  n=$(bash "$debs_sh" unpack --root "$root" "$fdl"/*.deb)
  # Merged /usr, as Debian 12 (usr-is-merged) has it: /bin, /sbin, /lib are links into /usr.
  local d
  for d in bin sbin lib; do
    if [[ -d $root/$d && ! -L $root/$d ]]; then
      mkdir -p "$root/usr/$d"
      cp -a "$root/$d/." "$root/usr/$d/"
      rm -rf "$root/$d"
    fi
    ln -sfn "usr/$d" "$root/$d"
  done
  # What base-passwd's maintainer scripts would have made.
  printf 'root:x:0:0:root:/root:/bin/bash\n' >"$root/etc/passwd"
  printf 'root:x:0:\n' >"$root/etc/group"
  printf 'root:*:19000:0:99999:7:::\n' >"$root/etc/shadow"
  printf 'root:*::\n' >"$root/etc/gshadow"
  chmod 640 "$root/etc/shadow" "$root/etc/gshadow"
  printf 'passwd: files\ngroup: files\nshadow: files\n' >"$root/etc/nsswitch.conf"
  # libpam-runtime's (pam-auth-update with its one profile, unix: adduser's chfn goes through
  # PAM): the templates in /usr/share/pam with the placeholders filled in.
  local f t
  for t in auth account session password; do
    f=$root/usr/share/pam/common-$t
    [[ -f $f ]] || skip "no $f in libpam-runtime"
    sed -e 's/^\$auth_primary$/auth [success=1 default=ignore] pam_unix.so nullok/' \
        -e 's/^\$account_primary$/account [success=1 new_authtok_reqd=done default=ignore] pam_unix.so/' \
        -e 's/^\$session_primary$/session [default=1] pam_permit.so/' \
        -e 's/^\$password_primary$/password [success=1 default=ignore] pam_unix.so obscure yescrypt/' \
        -e 's/^\$session_additional$/session required pam_unix.so/' \
        -e '/^\$[a-z_]*$/d' "$f" >"$root/etc/pam.d/common-$t"
  done
  cp "$root/etc/pam.d/common-session" "$root/etc/pam.d/common-session-noninteractive"
  mkdir -p "$root"/{run,var/log,var/tmp,var/cache,opt/lqdg/modules}
  local m ko
  for m in "${kmods[@]}"; do
    ko=$(compgen -G "$x/*/modules/*/$m" || compgen -G "$x/usr/*/modules/*/$m") || true
    [[ -n $ko ]] || skip "module $m not found in $(basename "$(deb_of "$kpkg")")"
    cp "$ko" "$root/opt/lqdg/modules/"
  done
  cp "$deb" "$root/opt/lqdg/"
  cp "$here/guest_board_flight.sh" "$root/opt/lqdg/guest.sh"
  cp "$here/guest_flight.sh" "$root/opt/lqdg/guest_flight.sh"
  info "$n arm64 packages unpacked into the guest's root and its dpkg database"
}

if ((flight)); then flight_root; else timing_root; fi

{
  cat <<EOF2
#!/bin/busybox sh
# Generated by tests/vm/board-vm.sh.
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sysfs /sys
/bin/busybox mount -t devtmpfs devtmpfs /dev
/bin/busybox mount -t tmpfs tmpfs /tmp
/bin/busybox mount -t tmpfs tmpfs /run
# applet links for what no package provides (existing files stay)
/bin/busybox --install -s /bin
export PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root TMPDIR=/tmp
echo "lqdg-vm: \$(uname -srvm)"
EOF2
  if ((flight)); then
    # busybox's ip knows no vcan: iproute2's, by its path. The vcan interface is named can0,
    # as the unit's ExecStart (--can can0) expects on the board.
    cat <<EOF2
status=1
setup() {
  for m in ${kmods[*]##*/}; do
    insmod /opt/lqdg/modules/\$m || { echo "lqdg-vm: insmod \$m failed"; return 1; }
  done
  /usr/bin/ip link set lo up && /usr/bin/ip link add dev can0 type vcan &&
    /usr/bin/ip link set can0 up || { echo "lqdg-vm: cannot create the vcan interface can0"; return 1; }
}
if setup; then
  echo "lqdg-vm: can0 (vcan) up, running guest.sh"
  cd /opt/lqdg && /bin/dash ./guest.sh </dev/null
  status=\$?
fi
EOF2
  else
    cat <<EOF2
/bin/bash /opt/lqdg/board-check --fw /usr/bin/lqdg-fw --cyclictest /usr/bin/cyclictest \\
  --duration $duration </dev/null
status=\$?
EOF2
  fi
  cat <<'EOF2'
printf '\nLQDG-VM-RESULT %s\n' "$status"
poweroff -f
EOF2
} >"$root/init"
chmod 755 "$root/init"
(cd "$root" && find . -print0 | LC_ALL=C sort -z | cpio --null -o -H newc -R 0:0 --quiet) |
  gzip -1 >"$work/initrd.gz"
info "kernel $(basename "$vmlinuz"), initramfs $(du -k "$work/initrd.gz" | cut -f1) KiB"
info "booting (qemu-system-aarch64 virt cortex-a72 TCG, $cpus CPUs, timeout $timeout_s s); console in $log"
t0=$SECONDS
timeout --kill-after=10 "$timeout_s" \
  qemu-system-aarch64 -M virt -cpu cortex-a72 -accel tcg,thread=multi -smp "$cpus" -m 1024 \
    -kernel "$vmlinuz" -initrd "$work/initrd.gz" \
    -append "console=ttyAMA0 panic=-1 quiet" -nographic -no-reboot </dev/null 2>&1 |
  sed -u -e 's/\r//g' | tee "$log" || true
info "vm run took $((SECONDS - t0)) s"
result=$(grep -aE '^LQDG-VM-RESULT [0-9]+$' "$log" | tail -n1 | cut -d' ' -f2) || true
[[ -n $result ]] || fail "no LQDG-VM-RESULT line (timeout or panic; console in $log)"
exit "$result"
