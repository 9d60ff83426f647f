#!/usr/bin/env bash
# vm-run.sh: run a guest script inside a real Linux kernel that has SocketCAN (vcan), for
# tests that need a CAN stack the host kernel lacks (it is built without CONFIG_CAN).
#
# Usage:
#   tests/vm/vm-run.sh --cache DIR [--timeout SECONDS] [--mem MB] [--cpus N] [--log FILE]
#                      --script GUEST_SCRIPT [FILE...]
#
#   --cache DIR       where the kernel, its CAN/tbf modules, busybox and can-utils are kept
#                     (prepared on the first run with apt-get download, re-used afterwards;
#                     one entry per kernel version)
#   --timeout SECONDS wall-time limit for the VM (default 300)
#   --mem MB          guest memory (default 1024)
#   --cpus N          guest CPUs, 1..8 (default 1; multi-threaded TCG, one host thread each)
#   --log FILE        copy of the guest console (default DIR/last-run.log)
#   --script GUEST_SCRIPT
#                     shell script run in the guest as `sh ./guest.sh` in /opt/lqdg
#   FILE...           copied to /opt/lqdg/<basename>; ELF files get their shared libraries
#
# The guest (qemu TCG, one CPU) boots Debian's kernel with an initramfs holding busybox,
# candump/cansend/cangen/..., the host's ip, tc and dash (as /bin/sh), the given files and an
# /init that loads can, can-raw, can-dev, vcan and sch_tbf, brings up vcan0, runs the guest
# script and prints "LQDG-VM-RESULT <status>". Inside, PATH starts with /opt/lqdg.
#
# Exit status: the guest script's status (a guest script may exit 77 to skip); 1 when the
# guest printed no result line (timeout, kernel panic) or on a host-side error; 2 on a usage
# error; 77, with a line "SKIP: ..." on stderr, when qemu-system-x86_64 or a host tool is
# missing or the packages cannot be downloaded or unpacked, so that ctest reports the test as
# skipped, never as passed.
set -euo pipefail

readonly CACHE_LAYOUT=v1   # bump when the cache entry's contents change
readonly KERNEL_META=linux-image-amd64
# Kernel modules, in insertion order (paths under lib/modules/<version>/).
readonly KMOD_PATHS=(kernel/net/can/can.ko kernel/net/can/can-raw.ko
                     kernel/drivers/net/can/dev/can-dev.ko kernel/drivers/net/can/vcan.ko
                     kernel/net/sched/sch_tbf.ko)
readonly CAN_TOOLS_REQUIRED=(candump cansend cangen)
readonly CAN_TOOLS_OPTIONAL=(cansequence canbusload canplayer cansniffer)
readonly HOST_TOOLS=(/usr/sbin/ip /usr/sbin/tc)   # busybox's ip/tc know neither vcan nor tbf
# The guest's /bin/sh. Not busybox sh: Debian's busybox prefers its own applets to PATH, so
# under it `tc` would always be busybox's tc, never /usr/sbin/tc.
readonly HOST_SH=/usr/bin/dash

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
info() { echo "vm-run: $*" >&2; }
fail() { echo "vm-run: error: $*" >&2; exit 1; }
skip() { echo "SKIP: $*" >&2; exit 77; }
usage_error() { echo "vm-run: $*" >&2; echo "try: $0 --help" >&2; exit 2; }

now_ms() { echo $(( $(date +%s%N) / 1000000 )); }
seconds_since() { local ms=$(( $(now_ms) - $1 )); printf '%d.%03d' $((ms / 1000)) $((ms % 1000)); }

# --- temporary files, removed on any exit; the VM stopped on a signal ---------------------
cleanup_paths=() vm_pid=""
cleanup() { local p; for p in "${cleanup_paths[@]}"; do rm -rf -- "$p"; done; }
stop_vm() { if [[ -n $vm_pid ]]; then kill -TERM "$vm_pid" 2>/dev/null || true; fi; }
trap cleanup EXIT
trap 'stop_vm; exit 130' INT
trap 'stop_vm; exit 143' TERM

# --- arguments ----------------------------------------------------------------------------
cache="" timeout_s=300 mem_mb=1024 cpus=1 log="" guest_script="" files=()
need_value() { [[ $# -ge 2 && -n $2 ]] || usage_error "$1 needs a value"; }
while [[ $# -gt 0 ]]; do
  case $1 in
    -h|--help) usage; exit 0 ;;
    --cache)   need_value "$@"; cache=$2; shift 2 ;;
    --timeout) need_value "$@"; timeout_s=$2; shift 2 ;;
    --mem)     need_value "$@"; mem_mb=$2; shift 2 ;;
    --cpus)    need_value "$@"; cpus=$2; shift 2 ;;
    --log)     need_value "$@"; log=$2; shift 2 ;;
    --script)  need_value "$@"; guest_script=$2; shift 2 ;;
    --)        shift; files+=("$@"); break ;;
    -*)        usage_error "unknown option: $1" ;;
    *)         files+=("$1"); shift ;;
  esac
done
[[ -n $cache ]] || usage_error "--cache DIR is required"
[[ -n $guest_script ]] || usage_error "--script GUEST_SCRIPT is required"
[[ $timeout_s =~ ^[1-9][0-9]*$ ]] || usage_error "--timeout must be a positive integer"
[[ $mem_mb =~ ^[1-9][0-9]*$ && $mem_mb -ge 128 ]] || usage_error "--mem must be an integer >= 128"
[[ $cpus =~ ^[1-8]$ ]] || usage_error "--cpus must be 1..8"
[[ -f $guest_script ]] || fail "guest script not found: $guest_script"
for f in "${files[@]}"; do
  [[ -f $f ]] || fail "not a regular file: $f"
done

# --- host requirements (missing ones make the test skip, not fail) ------------------------
command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 is not installed"
for tool in apt-get apt-cache dpkg-deb tar ldd cpio gzip timeout; do
  command -v "$tool" >/dev/null || skip "$tool is not installed"
done
for tool in "${HOST_TOOLS[@]}"; do
  [[ -x $tool ]] || skip "$tool (iproute2) is not installed"
done
[[ -x $HOST_SH ]] || skip "$HOST_SH is not installed"

mkdir -p "$cache"
cache=$(cd "$cache" && pwd)
log=${log:-$cache/last-run.log}
mkdir -p "$(dirname "$log")"

t_start=$(now_ms)

# --- the cache entry: kernel, modules, busybox, can-utils ---------------------------------
# The kernel package linux-image-amd64 depends on, e.g. linux-image-6.1.0-58-amd64.
kernel_package() {
  apt-cache depends "$KERNEL_META" 2>/dev/null |
    awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }'
}

# Fills the (new, empty) directory $1 with vmlinuz, modules/*.ko, busybox, can-utils/*.
build_cache_entry() {
  local out=$1 kpkg=$2 dl="$1/download" x="$1/unpack"
  mkdir -p "$dl" "$x/kernel" "$x/busybox" "$x/can-utils" "$out/modules" "$out/can-utils"

  info "downloading $kpkg busybox-static can-utils"
  # apt-get download writes into the current directory.
  if ! (cd "$dl" && apt-get download -q "$kpkg" busybox-static can-utils) >"$dl/apt.log" 2>&1; then
    cat "$dl/apt.log" >&2
    skip "apt-get download of $kpkg busybox-static can-utils failed"
  fi
  local kdeb bbdeb cudeb
  kdeb=$(compgen -G "$dl/${kpkg}_*.deb" | head -n1) || true
  bbdeb=$(compgen -G "$dl/busybox-static_*.deb" | head -n1) || true
  cudeb=$(compgen -G "$dl/can-utils_*.deb" | head -n1) || true
  [[ -n $kdeb && -n $bbdeb && -n $cudeb ]] || skip "apt-get download did not produce the .deb files"

  # Only the kernel image and the five modules (the full package unpacks to ~400 MB).
  local patterns=('./boot/vmlinuz-*') m
  for m in "${KMOD_PATHS[@]}"; do patterns+=("*/modules/*/$m"); done
  dpkg-deb --fsys-tarfile "$kdeb" | tar -x -C "$x/kernel" --wildcards "${patterns[@]}" ||
    skip "cannot unpack vmlinuz and the CAN/tbf modules from $(basename "$kdeb")"
  dpkg-deb -x "$bbdeb" "$x/busybox" || skip "cannot unpack $(basename "$bbdeb")"
  dpkg-deb -x "$cudeb" "$x/can-utils" || skip "cannot unpack $(basename "$cudeb")"

  local vmlinuz
  vmlinuz=$(compgen -G "$x/kernel/boot/vmlinuz-*" | head -n1) || true
  [[ -n $vmlinuz ]] || skip "no boot/vmlinuz-* in $(basename "$kdeb")"
  cp "$vmlinuz" "$out/vmlinuz"
  for m in "${KMOD_PATHS[@]}"; do
    local ko
    ko=$(compgen -G "$x/kernel/*/modules/*/$m" || compgen -G "$x/kernel/usr/*/modules/*/$m") || true
    [[ -n $ko ]] || skip "module $m not found in $(basename "$kdeb")"
    cp "$ko" "$out/modules/"
  done

  local busybox
  busybox=$(compgen -G "$x/busybox/bin/busybox" || compgen -G "$x/busybox/usr/bin/busybox") || true
  [[ -n $busybox ]] && "$busybox" true || skip "no working busybox in $(basename "$bbdeb")"
  cp "$busybox" "$out/busybox"

  local tool
  for tool in "${CAN_TOOLS_REQUIRED[@]}" "${CAN_TOOLS_OPTIONAL[@]}"; do
    if [[ -f $x/can-utils/usr/bin/$tool ]]; then
      cp "$x/can-utils/usr/bin/$tool" "$out/can-utils/"
    fi
  done
  for tool in "${CAN_TOOLS_REQUIRED[@]}"; do
    [[ -f $out/can-utils/$tool ]] || skip "$tool not found in $(basename "$cudeb")"
  done

  {
    echo "kernel $(dpkg-deb -f "$kdeb" Package) $(dpkg-deb -f "$kdeb" Version)"
    echo "busybox-static $(dpkg-deb -f "$bbdeb" Version)"
    echo "can-utils $(dpkg-deb -f "$cudeb" Version)"
    echo "prepared $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  } >"$out/MANIFEST"
  rm -rf "$dl" "$x"
}

kpkg=$(kernel_package) || true
if [[ -n $kpkg ]]; then
  # linux-image-<uname -r>: the name is the kernel version.
  entry="$cache/$CACHE_LAYOUT-$kpkg"
else
  # No package lists: fall back to the newest entry already prepared, if any.
  entry=$(compgen -G "$cache/$CACHE_LAYOUT-linux-image-*" | sort -V | tail -n1) || true
  [[ -n $entry ]] ||
    skip "apt-cache depends $KERNEL_META names no kernel package (run apt-get update)"
  info "apt-cache names no kernel package; using the cached $(basename "$entry")"
fi

cache_state=hit
if [[ ! -d $entry ]]; then
  # One preparer at a time; the entry appears by rename only when complete.
  locked=0
  if command -v flock >/dev/null; then
    exec 9>"$cache/.lock"
    flock -n 9 || { info "waiting for the cache lock ($cache/.lock)"; flock 9; }
    locked=1
    # Left-overs of interrupted preparations (no one else holds the lock).
    rm -rf "$cache"/.tmp-*
  fi
  if [[ ! -d $entry ]]; then
    tmp_entry=$(mktemp -d "$cache/.tmp-$(basename "$entry").XXXXXX")
    cleanup_paths+=("$tmp_entry")
    build_cache_entry "$tmp_entry" "$kpkg"
    mv -T "$tmp_entry" "$entry" 2>/dev/null || [[ -d $entry ]] || fail "cannot create $entry"
    cache_state=built
  fi
  if [[ $locked -eq 1 ]]; then exec 9>&-; fi
fi
info "cache: $entry ($cache_state)"

# --- the initramfs ------------------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/lqdg-vm.XXXXXX")
cleanup_paths+=("$work")
root="$work/root"
mkdir -p "$root"/{bin,sbin,usr/bin,usr/sbin,lib/modules,proc,sys,dev,tmp,root,etc,opt/lqdg}

is_elf() { [[ $(head -c 4 -- "$1" 2>/dev/null) == $'\x7fELF' ]]; }

# Copies the host file $1 to the same absolute path in the initramfs (once).
install_host_file() {
  local dest="$root$1"
  [[ -e $dest ]] && return 0
  mkdir -p "$(dirname "$dest")"
  cp -L -- "$1" "$dest"
}

# Copies the shared libraries and the dynamic loader the ELF file $1 needs (as ldd lists them).
install_libraries() {
  local elf=$1 out line lib
  is_elf "$elf" || return 0
  if ! out=$(ldd -- "$elf" 2>&1); then
    # Static, or not for this machine: nothing ldd can tell us.
    [[ $out == *"not a dynamic executable"* ]] || info "ldd $elf: $out"
    return 0
  fi
  while read -r line; do
    case $line in
      *"=> not found"*) fail "$elf needs ${line%% *}, which ldd cannot find" ;;
      *" => /"*) lib=${line#* => }; lib=${lib%% (*} ;;
      /*)        lib=${line%% (*} ;;     # the dynamic loader
      *)         continue ;;             # linux-vdso.so.1, "statically linked"
    esac
    install_host_file "$lib"
  done <<<"$out"
}

# Installs file $1 as $2 (a path inside the guest) with its libraries.
install_file() {
  cp -L -- "$1" "$root$2"
  install_libraries "$1"
}

t_initrd=$(now_ms)
install_file "$entry/busybox" /bin/busybox
for m in "${KMOD_PATHS[@]}"; do
  cp "$entry/modules/$(basename "$m")" "$root/lib/modules/"
done
for tool in "$entry"/can-utils/*; do
  install_file "$tool" "/usr/bin/$(basename "$tool")"
done
for tool in "${HOST_TOOLS[@]}"; do
  install_file "$tool" "$tool"
done
install_file "$HOST_SH" /bin/sh
for f in "${files[@]}"; do
  dest="/opt/lqdg/$(basename "$f")"
  [[ ! -e $root$dest && $(basename "$f") != guest.sh ]] ||
    fail "two files would be /opt/lqdg/$(basename "$f")"
  install_file "$f" "$dest"
done
cp -- "$guest_script" "$root/opt/lqdg/guest.sh"
chmod 755 "$root/opt/lqdg/guest.sh"

modules=()
for m in "${KMOD_PATHS[@]}"; do modules+=("$(basename "$m" .ko)"); done

# /init runs under busybox sh (applets first): ip and sh (dash) are called by their full paths.
cat >"$root/init" <<EOF
#!/bin/busybox sh
# Generated by tests/vm/vm-run.sh.
export PATH=/opt/lqdg:/usr/sbin:/usr/bin:/sbin:/bin
export HOME=/root TMPDIR=/tmp
# No applet links yet, and busybox runs some applets through /proc/self/exe: full names.
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sysfs /sys
/bin/busybox mount -t devtmpfs devtmpfs /dev
/bin/busybox mount -t tmpfs tmpfs /tmp
# Applet links in /bin; existing files (/bin/sh) stay, /usr/sbin/ip and tc come first in PATH.
/bin/busybox --install -s /bin

setup() {
  for m in ${modules[*]}; do
    insmod /lib/modules/\$m.ko || { echo "lqdg-vm: insmod \$m.ko failed"; return 1; }
  done
  /usr/sbin/ip link set lo up || { echo "lqdg-vm: cannot bring up lo"; return 1; }
  /usr/sbin/ip link add dev vcan0 type vcan && /usr/sbin/ip link set vcan0 up ||
    { echo "lqdg-vm: cannot create vcan0"; return 1; }
}

if setup; then
  echo "lqdg-vm: vcan0 up, running guest.sh"
  cd /opt/lqdg && /bin/sh ./guest.sh </dev/null
  status=\$?
  uptime=\$(cut -d' ' -f1 /proc/uptime)
  echo "lqdg-vm: guest.sh exited with status \$status (guest uptime \$uptime s)"
else
  echo "lqdg-vm: setup failed, guest.sh not run"
  status=1
fi
printf '\nLQDG-VM-RESULT %s\n' "\$status"
poweroff -f
EOF
chmod 755 "$root/init"

(cd "$root" && find . -print0 | LC_ALL=C sort -z | cpio --null -o -H newc -R 0:0 --quiet) |
  gzip -1 >"$work/initrd.gz"
info "initramfs: $(du -k "$work/initrd.gz" | cut -f1) KiB gzip'd," \
     "built in $(seconds_since "$t_initrd") s"
info "prepare took $(seconds_since "$t_start") s (cache $cache_state)"

# --- boot ---------------------------------------------------------------------------------
info "booting (qemu TCG, ${cpus} CPU, ${mem_mb} MB, timeout ${timeout_s} s); console also in $log"
t_vm=$(now_ms)
# qemu runs in the background so that a signal to this script can stop it (see stop_vm);
# its console goes through a fifo to stdout and the log.
mkfifo "$work/console"
sed -u -e 's/\r//g' -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' -e 's/\x1bc//g' <"$work/console" |
  tee "$log" &
console_pid=$!
timeout --kill-after=10 "$timeout_s" \
  qemu-system-x86_64 -accel tcg,thread=multi -m "$mem_mb" -smp "$cpus" \
    -kernel "$entry/vmlinuz" -initrd "$work/initrd.gz" \
    -append "console=ttyS0 panic=-1 quiet" -nographic -no-reboot \
    </dev/null >"$work/console" 2>&1 &
vm_pid=$!
qemu_status=0
wait "$vm_pid" || qemu_status=$?
vm_pid=""
wait "$console_pid" || true
info "vm run took $(seconds_since "$t_vm") s"

result=$(grep -aE '^LQDG-VM-RESULT [0-9]+$' "$log" | tail -n1 | cut -d' ' -f2) || true
if [[ -z $result ]]; then
  if [[ $qemu_status -eq 124 || $qemu_status -eq 137 ]]; then
    fail "no LQDG-VM-RESULT line: the VM timed out after $timeout_s s (console in $log)"
  fi
  fail "no LQDG-VM-RESULT line (kernel panic or qemu failure, exit $qemu_status; console in $log)"
fi
info "guest result: $result"
exit "$result"
