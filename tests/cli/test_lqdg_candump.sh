#!/usr/bin/env bash
# End-to-end tests of the lqdg-candump executable (registered as ctest "cli_lqdg_candump").
#   usage: test_lqdg_candump.sh <lqdg-candump> <scratch directory>
# The decoder's fields are checked against the reference vectors in tests/host/test_candump.cpp;
# this checks the program around it: files and stdin, JSON lines on stdout, the summary on
# stderr, options, exit status. Needs bash and grep only. Every check runs; the script fails
# at the end if any did.
set -u

BIN=${1:?lqdg-candump binary}
WORK=${2:?scratch directory}
mkdir -p "$WORK"

# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
lines_of() { printf '%s\n' "$1" | grep -c -- "${2:-.}"; }

# The issue's example (a 4-ESC RawCommand from node 10), a 3-frame esc.Status from node 33 made
# by the reference implementation (tests/data/dronecan_vectors.json), and lines that are not
# DroneCAN.
cat >"$WORK/rig.log" <<'EOF'
(1797104428.403154) can0 1404060A#E80F407B82E80FC3
(1797104428.404000) can0 1D040A21#0921FFFFFFFF0B89
(1797104428.404100) can0 1D040A21#80C8B3E35DFFFF29
(1797104428.404200) can0 1D040A21#7FEC49
(1797104428.405000) can0 123#0011
this is not a candump line
(1797104428.406000) can0 1404060A#E80F407B82E80FC3
EOF

out=$("$BIN" "$WORK/rig.log" 2>"$WORK/err"); rc=$?
err=$(cat "$WORK/err")
check "a log with bad lines still exits 0" test "$rc" -eq 0
check "two transfers" test "$(lines_of "$out" '"type":')" -eq 2
check "RawCommand fields" grep -qF '"type":"uavcan.equipment.esc.RawCommand","dtid":1030,"src":10,"dst":null,"tid":3,"prio":20,"fields":{"cmd":[1000,2000,3000,4000]}' <<<"$out"
check "esc.Status reassembled from 3 frames" grep -qF '"type":"uavcan.equipment.esc.Status","dtid":1034,"src":33' <<<"$out"
check "exact timestamp of the first frame" grep -qF '{"t":1797104428.403154,' <<<"$out"
check "11-bit frame reported" grep -qF '"error":"not_dronecan","reason":"11-bit CAN ID"' <<<"$out"
check "unparseable line reported with its number" grep -qF '"line":6,"error":"unparseable_line"' <<<"$out"
check "repeat of a delivered transfer reported" grep -qF '"error":"unexpected_tid"' <<<"$out"
check "one JSON object per line" test "$(lines_of "$out" '^{.*}$')" -eq "$(lines_of "$out")"
check "summary on stderr" grep -qF 'lqdg-candump: 7 lines, 6 frames, 2 transfers, 3 errors' <<<"$err"
check "summary by type" grep -qF 'uavcan.equipment.esc.Status 1' <<<"$err"

out=$("$BIN" <"$WORK/rig.log" 2>/dev/null)
check "stdin gives the same output" test "$(lines_of "$out")" -eq 5
out=$("$BIN" - --no-errors -q <"$WORK/rig.log" 2>"$WORK/err")
check "--no-errors prints transfers only" test "$(lines_of "$out")" -eq 2
check "--quiet prints no summary" test ! -s "$WORK/err"

# A transfer split across two files continues (logs rotated mid-transfer).
head -3 "$WORK/rig.log" >"$WORK/a.log"
tail -n +4 "$WORK/rig.log" >"$WORK/b.log"
out=$("$BIN" -q --no-errors "$WORK/a.log" "$WORK/b.log")
check "a transfer across two files" test "$(lines_of "$out" 'esc.Status')" -eq 1

"$BIN" "$WORK/does-not-exist.log" >/dev/null 2>"$WORK/err"; rc=$?
check "missing file: exit 1" test "$rc" -eq 1
check "missing file: named on stderr" grep -qF 'does-not-exist.log: cannot read candump log: no such file' "$WORK/err"

# Binary junk and a very long line: no crash, errors only.
head -c 20000 /dev/urandom >"$WORK/junk.bin"
out=$("$BIN" -q "$WORK/junk.bin"); rc=$?
check "random bytes: exit 0" test "$rc" -eq 0
check "random bytes: no transfer" test "$(lines_of "$out" '"type":')" -eq 0

"$BIN" --help >"$WORK/help" 2>&1; rc=$?
check "--help exits 0" test "$rc" -eq 0
check "--help names the input format" grep -qF 'candump -L' "$WORK/help"
"$BIN" --no-such-option >/dev/null 2>&1; rc=$?
check "unknown option refused" test "$rc" -ne 0

finish
