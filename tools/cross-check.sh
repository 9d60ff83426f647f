#!/usr/bin/env bash
# Builds the core for aarch64 Linux (the rig's board) and runs it there under qemu-user, next
# to the same program built for this host, and compares what they computed:
#   tools/cross-check.sh            # needs g++-aarch64-linux-gnu and qemu-user (Debian)
# The program (tools/cross/core_digest.cpp) runs the core in float: the start-up design of
# every gain (discrete game and LQR Riccati solutions), 3 s of the control loop, a DroneCAN
# round trip. Values must agree to 1e-4 (relative; different libm and instruction selection);
# the DroneCAN bytes exactly. Takes about 3 minutes (two compiles of the solvers, in parallel).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/build/cross"
mkdir -p "$out"
for tool in g++ aarch64-linux-gnu-g++ qemu-aarch64; do
  command -v "$tool" >/dev/null ||
    { echo "cross-check: $tool not found (apt-get install g++-aarch64-linux-gnu qemu-user)" >&2; exit 2; }
done
flags=(-std=c++20 -O2 -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
       -Wdouble-promotion -Werror -Wno-error=array-bounds -Wno-error=maybe-uninitialized
       -I"$root/include" -isystem /usr/include/eigen3)
src="$root/tools/cross/core_digest.cpp"
start=$SECONDS
echo "cross-check: compiling for x86-64 and aarch64 ..."
g++ "${flags[@]}" "$src" -o "$out/digest-x86_64" 2>"$out/x86_64.log" & host=$!
aarch64-linux-gnu-g++ "${flags[@]}" "$src" -o "$out/digest-aarch64" 2>"$out/aarch64.log" & arm=$!
wait "$host" || { cat "$out/x86_64.log" >&2; exit 1; }
wait "$arm" || { cat "$out/aarch64.log" >&2; exit 1; }
echo "cross-check: compiled in $((SECONDS - start)) s"
"$out/digest-x86_64" >"$out/x86_64.txt"
qemu-aarch64 -L /usr/aarch64-linux-gnu "$out/digest-aarch64" >"$out/aarch64.txt"
file "$out/digest-aarch64" | sed "s|$out/||"
paste -d' ' "$out/x86_64.txt" "$out/aarch64.txt" | awk '
  $1 != $3 { printf "cross-check: line %d: %s vs %s\n", NR, $1, $3; bad++; next }
  { d = $2 - $4; d = d < 0 ? -d : d; m = $2 < 0 ? -$2 : $2; tol = 1e-4 * m + 1e-6
    if ($1 ~ /^raw_command|frames$/) tol = 0
    if (d > tol) { printf "cross-check: %s differs: %s (x86-64) vs %s (aarch64)\n", $1, $2, $4; bad++ }
    else if (d > 0) near++; else same++ }
  END { printf "cross-check: %d values identical, %d within tolerance, %d differ\n", same, near, bad
        exit bad > 0 }'
