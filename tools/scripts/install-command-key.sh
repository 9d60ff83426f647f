#!/usr/bin/env bash
# The board's operator command key and counter directory (docs/security.md, "Keys"): what the
# Debian package's postinst runs, and what to run by hand on a board installed otherwise.
# Idempotent: an existing key is kept (its id printed), never overwritten.
#
#   usage: install-command-key.sh [--group GROUP] [--etc DIR] [--state DIR] [--lqdg-cmd PATH]
#     --group     the firmware's group: may read the key and write the counters (default lqdg)
#     --etc       where command.key goes (default /etc/lqdg)
#     --state     the counter file's directory (default /var/lib/lqdg)
#     --lqdg-cmd  the lqdg-cmd to run (default: lqdg-cmd on PATH)
# Creates DIR/command.key (mode 0640, owner root, the group's), DIR (0755) and the state
# directory (0770, root:GROUP) if missing.
# Exit status: 0 done (created or kept), 1 a step failed (its message on stderr), 2 a bad option.
set -eu
group=lqdg etc=/etc/lqdg state=/var/lib/lqdg cmd=lqdg-cmd
while [ $# -gt 0 ]; do
  case $1 in
    --group) group=${2:?--group needs a value}; shift 2 ;;
    --etc) etc=${2:?--etc needs a value}; shift 2 ;;
    --state) state=${2:?--state needs a value}; shift 2 ;;
    --lqdg-cmd) cmd=${2:?--lqdg-cmd needs a value}; shift 2 ;;
    -h | --help) sed -n '2,13s/^# \{0,1\}//p' "$0"; exit 0 ;;
    *) echo "install-command-key: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if ! getent group "$group" >/dev/null; then
  echo "install-command-key: no group '$group' (make it first: addgroup --system $group)" >&2
  exit 1
fi
install -d -m 0755 "$etc" || exit 1
install -d -m 0770 -o root -g "$group" "$state" || exit 1
"$cmd" keygen --out "$etc/command.key" --group "$group" --mode 640 --if-missing || exit 1
