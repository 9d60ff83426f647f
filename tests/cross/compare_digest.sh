#!/usr/bin/env bash
# Compares the core digest of this host with the target's (run under its emulator):
#   compare_digest.sh <host digest program> <target digest program> [emulator words...]
# Every value must agree to 1e-4 relative (+1e-6 absolute), the DroneCAN bytes and frame
# counts exactly. Prints the counts of identical / near / differing values.
set -euo pipefail
host="$1"
target="$2"
shift 2
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$host" >"$work/host.txt"
"$@" "$target" >"$work/target.txt"
if [[ $(wc -l <"$work/host.txt") -ne $(wc -l <"$work/target.txt") ]]; then
  echo "compare_digest: the two programs printed a different number of values" >&2
  diff "$work/host.txt" "$work/target.txt" >&2 || true
  exit 1
fi
paste -d' ' "$work/host.txt" "$work/target.txt" | awk '
  $1 != $3 { printf "compare_digest: line %d: %s vs %s\n", NR, $1, $3; bad++; next }
  { d = $2 - $4; d = d < 0 ? -d : d; m = $2 < 0 ? -$2 : $2; tol = 1e-4 * m + 1e-6
    if ($1 ~ /^raw_command|frames$/) tol = 0
    if (d > tol) { printf "compare_digest: %s differs: %s (host) vs %s (target)\n", $1, $2, $4; bad++ }
    else if (d > 0) near++; else same++ }
  END { printf "compare_digest: %d values identical, %d within tolerance, %d differ\n", same, near, bad
        exit bad > 0 }'
