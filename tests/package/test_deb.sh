#!/usr/bin/env bash
# The lqdg-fw Debian package end to end (ctest "package_deb", and "package_deb_arm64" in the
# aarch64 preset): tools/scripts/make-deb.sh makes the .deb from this build tree; the test
# unpacks it into a scratch root as dpkg would install it and runs the INSTALLED lqdg-fw
# --sim-rig there with its default configuration, the package's /etc/lqdg/rig.toml.
#   usage: test_deb.sh <make-deb.sh> <build dir> <scratch directory> [<qemu-aarch64>]
# Checked: the control fields (architecture, Depends from the shared libraries, adduser), the
# files where a Debian system expects them, /etc/lqdg/rig.toml declared a conffile, every
# library a program needs provided by a package the Depends name, no path of the build machine
# in any installed file, the units' ExecStart naming the installed paths, the maintainer
# scripts' syntax; then the installed firmware flies, reads /etc/lqdg/rig.toml (an edit there
# shows in its log), and refuses a broken one naming it. The command key (amd64): the
# postinst's command_key() runs in the root, makes /etc/lqdg/command.key (0640 root:lqdg) and
# /var/lib/lqdg, keeps the key when run again, and the installed firmware, as the user lqdg,
# reads that key and writes its counter file there.
# How the scratch root is entered:
#   amd64 (this machine): the libraries ldd names are copied in, and the firmware runs in a
#     chroot in private mount and network namespaces with /proc mounted (root needed: without
#     it the test reports itself skipped, 77).
#   arm64: the Depends are resolved, package by package, in the arm64 sysroot's .debs and
#     unpacked into the root (what `apt install ./lqdg-fw_*_arm64.deb` pulls in on a board),
#     and qemu-aarch64 -L <root> runs the firmware with that root as its / for every path it
#     opens, so the dynamic loader, the libraries and /etc/lqdg/rig.toml all come from it.
set -u
MAKE_DEB=${1:?make-deb.sh}
BUILD=${2:?build dir}
WORK=${3:?scratch directory}
QEMU=${4:-}
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/../cli/checks.sh"
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=$(cd "$BUILD" && pwd)

if [[ -z $QEMU ]] && ((EUID != 0)); then
  echo "SKIPPED: running the installed firmware in a chroot needs root"
  exit 77
fi
rm -rf "$WORK"
mkdir -p "$WORK/out"
deb=$(bash "$MAKE_DEB" "$BUILD" "$WORK/out" 2>"$WORK/make-deb.log" | tail -n1)
cat "$WORK/make-deb.log"
check "make-deb.sh made a package" test -f "$deb"
[[ -f $deb ]] || { finish; exit 1; }

want_arch=amd64 want_cpu=x86_64
[[ -n $QEMU ]] && want_arch=arm64 want_cpu=aarch64
field() { dpkg-deb -f "$deb" "$1"; }
check "Package: lqdg-fw" test "$(field Package)" = lqdg-fw
check "Architecture: $want_arch" test "$(field Architecture)" = "$want_arch"
check "the file is named lqdg-fw_<version>_$want_arch.deb" \
  test "$(basename "$deb")" = "lqdg-fw_$(field Version)_$want_arch.deb"
depends=$(field Depends)
echo "Depends: $depends"
in_depends() {  # in_depends <package>: the Depends field names it
  local re
  re=$(sed 's/[][+.*^$()|?{}\\]/\\&/g' <<<"$1")
  grep -Eq "(^|, )$re( |,|$)" <<<"$depends"
}
for p in adduser libc6 libstdc++6 liblcm1 libgcc-s1; do
  check "Depends names $p" in_depends "$p"
done

dpkg-deb -c "$deb" | awk '{ print $6 }' | sed 's|^\./|/|' >"$WORK/contents"
for f in /usr/bin/lqdg-fw /usr/bin/lqdg-cmd /usr/bin/lqdg-candump /usr/bin/lqdg-design \
         /usr/bin/lqdg-rig-sim /usr/bin/lqdg-log-record /etc/lqdg/rig.toml /lib/systemd/system/lqdg-fw.service \
         /lib/systemd/system/lqdg-can@.service /usr/share/doc/lqdg-fw/copyright \
         /usr/share/doc/lqdg-fw/firmware.md /usr/share/doc/lqdg-fw/examples/80-lqdg-can0.network \
         /usr/share/lqdg/lcm/command_t.lcm /usr/lib/lqdg/install-command-key.sh \
         /usr/lib/sysctl.d/60-lqdg.conf \
         /usr/lib/python3/dist-packages/lqdg_lcm/__init__.py \
         /usr/lib/python3/dist-packages/lqdg_lcm/telemetry_t.py; do
  check "the package holds $f" grep -qxF "$f" "$WORK/contents"
done
check "install-command-key.sh is installed executable" \
  bash -c "dpkg-deb -c '$deb' | grep -Eq '^-rwxr-xr-x .* \./usr/lib/lqdg/install-command-key\.sh\$'"
check "nothing under /usr/local or /usr/etc" bash -c "! grep -Eq '^/usr/(local|etc)' '$WORK/contents'"
mkdir -p "$WORK/ctl"
dpkg-deb -e "$deb" "$WORK/ctl"
check "/etc/lqdg/rig.toml is a conffile" grep -qxF /etc/lqdg/rig.toml "$WORK/ctl/conffiles"
for s in postinst prerm postrm; do
  check "$s is a valid sh script" sh -n "$WORK/ctl/$s"
done
check "postinst makes the system user lqdg" grep -q -- '--gecos "lqdg flight controller" lqdg$' "$WORK/ctl/postinst"
check "postinst's command_key runs the packaged install-command-key.sh for the group lqdg" \
  grep -qx '  /usr/lib/lqdg/install-command-key.sh --group lqdg --lqdg-cmd /usr/bin/lqdg-cmd' \
  "$WORK/ctl/postinst"
check "postinst calls command_key after make_user" \
  bash -c "grep -A1 -x '    make_user' '$WORK/ctl/postinst' | grep -qx '    command_key'"
check "postrm removes the key and the counters on purge" \
  bash -c "grep -qx '      rm -f /etc/lqdg/command.key' '$WORK/ctl/postrm' && grep -qx '      rm -rf /var/lib/lqdg' '$WORK/ctl/postrm'"

root=$WORK/root
mkdir -p "$root"
dpkg -x "$deb" "$root"
# The sysctl drop-in lets the command socket have the receive buffer lqdg-fw asks for
# (LcmCommands::kRecvBufBytes, written there as "<n>u << <shift>").
want_rmem=$(sed -n 's/.*kRecvBufBytes = \([0-9]*\)u << \([0-9]*\);.*/\1 \2/p' \
  "$SRC/src/include/lqdg/host/command_lcm.hpp")
check "60-lqdg.conf raises net.core.rmem_max to the command socket's request" \
  grep -qx "net.core.rmem_max = $(( ${want_rmem% *} << ${want_rmem#* } ))" \
  "$root/usr/lib/sysctl.d/60-lqdg.conf"
# No path of the build machine in anything installed (the programs' strings included).
for p in "$SRC" "$BUILD"; do
  check "no installed file contains $p" bash -c "! grep -rqaF -- '$p' '$root'"
done
check "lqdg-fw.service runs /usr/bin/lqdg-fw with /etc/lqdg/rig.toml" \
  grep -qx 'ExecStart=/usr/bin/lqdg-fw --config /etc/lqdg/rig.toml --can can0 .*' \
  "$root/lib/systemd/system/lqdg-fw.service"
check "lqdg-fw.service runs as lqdg" grep -qx 'User=lqdg' "$root/lib/systemd/system/lqdg-fw.service"
check "lqdg-fw.service gives it /var/lib/lqdg for the counters (StateDirectory=lqdg)" \
  grep -qx 'StateDirectory=lqdg' "$root/lib/systemd/system/lqdg-fw.service"
check "lqdg-fw.service reads the key at the default --key-file (no --key-file, no --insecure-commands)" \
  bash -c "! grep '^ExecStart=' '$root/lib/systemd/system/lqdg-fw.service' | grep -Eq -- '--(key-file|counter-file|insecure-commands)'"

# The installed Python types work with this machine's python3 (pure Python, any architecture):
# a telemetry record through encode and decode, and decode refusing another type's bytes.
if command -v python3 >/dev/null; then
  check "the installed lqdg_lcm Python types encode and decode a telemetry_t" \
    env PYTHONPATH="$root/usr/lib/python3/dist-packages" PYTHONDONTWRITEBYTECODE=1 python3 -c '
import lqdg_lcm
m = lqdg_lcm.telemetry_t()
m.step = 12345
d = lqdg_lcm.telemetry_t.decode(m.encode())
assert d.step == 12345, d.step
try:
    lqdg_lcm.telemetry_t.decode(lqdg_lcm.event_t().encode())
except ValueError:
    pass
else:
    raise SystemExit("decode took an event_t as a telemetry_t")
'
fi

# Every library a program needs comes from a package the Depends name (dpkg's database: this
# machine's, or the arm64 sysroot's).
admin=() triple=x86_64-linux-gnu
if [[ -n $QEMU ]]; then
  triple=aarch64-linux-gnu
  sysroot=$(sed -n 's/^LQDG_TARGET_SYSROOT:[A-Z]*=//p' "$BUILD/CMakeCache.txt")
  admin=(--admindir="$sysroot/var/lib/dpkg")
fi
needed_ok() {
  local lib pkg bad=0
  for lib in $(objdump -p "$root"/usr/bin/* 2>/dev/null | awk '$1 == "NEEDED" { print $2 }' | sort -u); do
    pkg=$(dpkg-query "${admin[@]}" -S "*/$triple/$lib" 2>/dev/null | head -n1 | cut -d: -f1)
    if [[ -z $pkg ]] || ! in_depends "$pkg"; then
      echo "  $lib: from '${pkg:-no package}', not in Depends"
      bad=1
    fi
  done
  return $bad
}
# objdump of the host reads arm64 ELF headers too (the NEEDED entries are not machine code).
check "every NEEDED library is in a package the Depends name" needed_ok

# Make the root runnable.
if [[ -n $QEMU ]]; then
  # The Depends' closure, from the sysroot's arm64 .debs (first alternative, versions aside).
  declare -A debs=() seen=()
  for d in "$sysroot"/debs/*.deb; do debs[$(dpkg-deb -f "$d" Package)]=$d; done
  queue=()
  split() { tr ',' '\n' <<<"$1" | sed -e 's/|.*//' -e 's/(.*)//' -e 's/:any//' -e 's/ //g' | grep -v '^$'; }
  mapfile -t queue < <(split "$depends")
  while ((${#queue[@]})); do
    p=${queue[0]}
    queue=("${queue[@]:1}")
    [[ -n ${seen[$p]:-} ]] && continue
    seen[$p]=1
    [[ -n ${debs[$p]:-} ]] || continue  # adduser and other non-library tools
    dpkg -x "${debs[$p]}" "$root"
    for f in Depends Pre-Depends; do
      mapfile -t -O "${#queue[@]}" queue < <(split "$(dpkg-deb -f "${debs[$p]}" "$f")")
    done
  done
  echo "unpacked ${!seen[*]} into the root (those the sysroot has)"
  run() { "$QEMU" -L "$root" "$root/usr/bin/lqdg-fw" "$@"; }
else
  while read -r lib; do
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done < <(ldd "$root"/usr/bin/lqdg-fw | grep -o '/[^ ]*' | sort -u)
  mkdir -p "$root/proc"
  run() {
    unshare -m -n --fork sh -c 'mount -t proc proc "$0/proc" && exec chroot "$0" /usr/bin/lqdg-fw "$@"' \
      "$root" "$@"
  }
fi

run --version >"$WORK/version" 2>&1
cat "$WORK/version"
check "the installed lqdg-fw --version names version, git, build type, $want_arch" \
  grep -Eq "^lqdg-fw $(field Version) \(git ([0-9a-f]{7,}(-dirty)?|unknown), [A-Za-z]+, $want_cpu-linux, " "$WORK/version"

# Flown with its default configuration: the root's /etc/lqdg/rig.toml, edited to a 250 Hz loop
# so the log shows which file it read.
sed -i 's/^period_s = [0-9.]*/period_s = 0.004/' "$root/etc/lqdg/rig.toml"
run --sim-rig --no-lcm --rt-priority 0 --no-mlock --arm-after 0.3 --status-period 1 \
  --duration 3 >"$WORK/summary.json" 2>"$WORK/log"
fw_rc=$?
echo "--- log"; cat "$WORK/log"; echo "--- summary"; cat "$WORK/summary.json"
check "the installed firmware flew and exited 0" test "$fw_rc" -eq 0
check "it read /etc/lqdg/rig.toml (250 Hz after the edit)" \
  grep -q '^lqdg-fw: /etc/lqdg/rig.toml, .* at 250 Hz on the simulated rig' "$WORK/log"
# Armed, or at least took the arm command: whether it stays ARMED on the default (tight) timing
# limits depends on this machine keeping real time, which cli_lqdg_fw_sim judges.
check "it took the arm command" grep -q 'DISARMED -> ARMING (arm_command)' "$WORK/log"
check "the loop ran" grep -Eq '"steps": [1-9][0-9]*' "$WORK/summary.json"

# The command key as the package's postinst makes it (amd64: in the chroot; the arm64 root has
# no shell qemu-user could run the script with). The root gets what command_key() needs: sh,
# bash, env, install, getent and their libraries (lqdg-cmd's too), and the user and group lqdg
# as make_user() would have made them with adduser (not in the root: it is Perl).
if [[ -z $QEMU ]]; then
  uid=990 gid=990
  mkdir -p "$root/bin" "$root/usr/bin" "$root/dev"
  [[ -e $root/dev/null ]] || { mknod -m 666 "$root/dev/null" c 1 3 && mknod -m 444 "$root/dev/urandom" c 1 9; }
  cp -L "$(command -v dash)" "$root/bin/sh"
  for t in bash env install getent; do cp -L "$(command -v "$t")" "$root/usr/bin/$t"; done
  while read -r lib; do
    [[ -e $root$lib ]] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done < <(ldd "$root/bin/sh" "$root"/usr/bin/{bash,env,install,getent,lqdg-cmd} | grep -v ':$' |
    grep -o '/[^ ]*' | sort -u)
  printf 'root:x:0:0:root:/root:/bin/sh\nlqdg:x:%d:%d:lqdg flight controller:/nonexistent:/usr/sbin/nologin\n' \
    "$uid" "$gid" >"$root/etc/passwd"
  printf 'root:x:0:\nlqdg:x:%d:\n' "$gid" >"$root/etc/group"
  # command_key() exactly as the postinst has it, called as the postinst calls it (as root).
  hook=$(sed -n '/^command_key() {$/,/^}$/p' "$WORK/ctl/postinst")
  in_root() {  # in_root [chroot options] <root> <command...>: chroot in its own namespaces
    unshare -m -n --fork sh -c 'mount -t proc proc "$0/proc" && exec chroot "$@"' "$root" "$@"
  }
  in_root "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin /bin/sh -e -c "$hook
command_key" >"$WORK/key.out" 2>&1
  rc=$?
  cat "$WORK/key.out"
  check "postinst's command_key exits 0 in the root" test "$rc" -eq 0
  check "... /etc/lqdg/command.key is 0640 root:lqdg" \
    test "$(stat -c '%a %u %g' "$root/etc/lqdg/command.key" 2>&1)" = "640 0 $gid"
  check "... /var/lib/lqdg is 0770 root:lqdg" \
    test "$(stat -c '%a %u %g' "$root/var/lib/lqdg" 2>&1)" = "770 0 $gid"
  key_sum=$(sha256sum <"$root/etc/lqdg/command.key")
  in_root "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin /bin/sh -e -c "$hook
command_key" >"$WORK/key2.out" 2>&1
  rc=$?
  check "command_key again (an upgrade) exits 0" test "$rc" -eq 0
  check "... and keeps the key" bash -c "test -s '$root/etc/lqdg/command.key' && test \"\$(sha256sum <'$root/etc/lqdg/command.key')\" = '$key_sum'"
  # The installed firmware as the unit runs it: the user lqdg, the default --key-file and
  # --counter-file, LCM on (in-process memq://: the chroot has no network).
  in_root --userspec="$uid:$gid" --groups="$gid" "$root" /usr/bin/lqdg-fw --sim-rig --lcm-url memq:// \
    --rt-priority 0 --no-mlock --arm-after 0.3 --status-period 0 --duration 1.5 \
    >"$WORK/key-summary.json" 2>"$WORK/key-log"
  rc=$?
  echo "--- log (user lqdg, with the key)"; cat "$WORK/key-log"; echo "--- summary"; cat "$WORK/key-summary.json"
  check "the installed firmware as lqdg, with the postinst's key, exits 0" test "$rc" -eq 0
  check "... it read the key and keeps its counters in /var/lib/lqdg" \
    grep -q '^lqdg-fw: commands: 1 key(s) from /etc/lqdg/command.key, counters in /var/lib/lqdg/command-counters$' \
    "$WORK/key-log"
  check "... its summary says command_mode authenticated" \
    grep -q '"command_mode": "authenticated"' "$WORK/key-summary.json"
  check "... it wrote its counter file as lqdg" \
    test "$(stat -c '%u' "$root/var/lib/lqdg/command-counters" 2>&1)" = "$uid"
  check "... and armed on --arm-after (its own heartbeat)" \
    grep -q 'DISARMED -> ARMING (arm_command)' "$WORK/key-log"
fi

# lintian: no tag left that is not overridden (firmware/package/lintian-overrides, each with
# its reason).
if command -v lintian >/dev/null; then
  lintian --tag-display-limit 0 "$deb" >"$WORK/lintian" 2>&1
  grep -v 'running with root privileges' "$WORK/lintian"
  check "lintian: no error or warning that is not overridden" \
    bash -c "! grep -Eq '^[EW]: ' '$WORK/lintian'"
else
  fail "lintian is missing (Debian package lintian)"
fi

# The installed units pass systemd-analyze verify, without a single warning, in the installed
# layout: the root gets this machine's own units (targets) and /sbin/ip beside them.
if command -v systemd-analyze >/dev/null; then
  cp -an /lib/systemd/system/. "$root/lib/systemd/system/"
  mkdir -p "$root/sbin"
  cp -L "$(command -v ip)" "$root/sbin/ip"
  systemd-analyze verify --man=no --root="$root" /lib/systemd/system/lqdg-fw.service \
    /lib/systemd/system/lqdg-can@can0.service >"$WORK/verify" 2>&1
  rc=$?
  cat "$WORK/verify"
  check "systemd-analyze verify passes on the installed units" test "$rc" -eq 0
  check "... with nothing to say" test ! -s "$WORK/verify"
else
  fail "systemd-analyze is missing (Debian package systemd)"
fi

# A broken /etc/lqdg/rig.toml: refused (exit 2), naming the file and the line.
sed -i 's/^period_s = [0-9.]*/period_s = "fast"/' "$root/etc/lqdg/rig.toml"
run --sim-rig --no-lcm --duration 0.5 >/dev/null 2>"$WORK/err"
rc=$?
cat "$WORK/err"
check "a broken /etc/lqdg/rig.toml is refused with exit 2" test "$rc" -eq 2
check "... naming the file and line" grep -q '/etc/lqdg/rig.toml:[0-9]*:[0-9]*: ' "$WORK/err"
finish
