#!/usr/bin/env bash
# vm-run.sh must report "skipped" (exit 77, a SKIP: line), never "passed", when it cannot run
# the VM: without qemu, and when the packages cannot be downloaded (registered as ctest
# "vm_run_skips"; it boots nothing).
#   usage: test_vm_run_skips.sh <tests/vm/vm-run.sh> <scratch directory>
set -u
RUN=${1:?vm-run.sh}
WORK=${2:?scratch directory}
rm -rf "$WORK"
mkdir -p "$WORK/bin-noqemu" "$WORK/bin-noapt"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/../cli/checks.sh"
printf '#!/bin/sh\nexit 0\n' >"$WORK/guest.sh"

# A PATH with every tool of this machine but qemu.
for d in /usr/local/bin /usr/bin /bin /usr/sbin /sbin; do
  for f in "$d"/*; do
    name=$(basename "$f")
    [[ $name == qemu-system-* || -e $WORK/bin-noqemu/$name ]] && continue
    ln -s "$f" "$WORK/bin-noqemu/$name"
  done
done
PATH=$WORK/bin-noqemu bash "$RUN" --cache "$WORK/cache1" --script "$WORK/guest.sh" \
  >"$WORK/out1" 2>"$WORK/err1"; rc=$?
check "without qemu: exit 77 (skipped)" test "$rc" -eq 77
check "without qemu: says so" grep -q "^SKIP: qemu-system-x86_64 is not installed" "$WORK/err1"

# apt-get that cannot download (no network, no such package): skipped, and no cache entry.
printf '#!/bin/sh\n[ "$1" = download ] && { echo "E: no network" >&2; exit 100; }\nexec /usr/bin/apt-get "$@"\n' \
  >"$WORK/bin-noapt/apt-get"
chmod +x "$WORK/bin-noapt/apt-get"
PATH=$WORK/bin-noapt:$PATH bash "$RUN" --cache "$WORK/cache2" --script "$WORK/guest.sh" \
  >"$WORK/out2" 2>"$WORK/err2"; rc=$?
check "download fails: exit 77 (skipped)" test "$rc" -eq 77
check "download fails: says so" grep -q "^SKIP: apt-get download" "$WORK/err2"
check "download fails: no cache entry left" test -z "$(find "$WORK/cache2" -maxdepth 1 -name 'v1-*' -print -quit)"

bash "$RUN" --cache "$WORK/cache3" >/dev/null 2>"$WORK/err3"; rc=$?
check "no --script: usage error 2" test "$rc" -eq 2
finish
