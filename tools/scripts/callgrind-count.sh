# Sourced by tools/count-*-instructions.sh: builds one counting executable of benchmarks/ and
# counts, with callgrind, the instructions executed inside its non-inlined lqdg_count_*
# functions. Before sourcing set `who` (the script's name, for messages) and `target` (the
# executable); PRESET (default release) and N (calls per mode, default 20000) come from the
# environment. Provides `count MODE` (the total instruction count of MODE) and $n.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
preset="${PRESET:-release}"
n="${N:-20000}"
if ! command -v valgrind >/dev/null || ! command -v callgrind_annotate >/dev/null; then
  echo "$who: needs valgrind (Debian: apt-get install valgrind)" >&2
  exit 2
fi
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" --target "$target" >/dev/null
bin="build/$preset/bin/$target"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

count() {  # count MODE: instructions (Ir) inside lqdg_count_* for one mode
  local what="$1" out="$tmp/$1.out"
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect='*lqdg_count_*' \
    "$bin" "$what" "$n" >"$tmp/$what.log" 2>&1 || {
    cat "$tmp/$what.log" >&2
    exit 1
  }
  callgrind_annotate "$out" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }'
}
