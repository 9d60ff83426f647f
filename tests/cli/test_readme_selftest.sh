#!/usr/bin/env bash
# test_readme.sh must be able to fail (ctest "cli_readme_catches_failures"). On a small README
# it must: leave the first ```sh block alone; run the later ones in a scratch copy of the tree,
# one command after another in the same directory, with build/dev/bin/ replaced; join a
# backslash continuation and a here-document into one command each; skip a command that needs
# a CAN interface and one that builds the project, printing why; name the command that failed
# and exit non-zero. Needs bash and grep.
#   usage: test_readme_selftest.sh <scratch directory>
set -u

WORK=${1:?scratch directory}
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
rm -rf "$WORK"
mkdir -p "$WORK/src/config" "$WORK/bin"

# shellcheck source=tests/cli/checks.sh
source "$HERE/checks.sh"

printf '#!/bin/sh\necho hello-from-bin "$@"\n' >"$WORK/bin/hello"
chmod +x "$WORK/bin/hello"
echo "period_s = 0.002" >"$WORK/src/config/rig.toml"
fence='```'
cat >"$WORK/src/README.md" <<EOF
# A README

${fence}sh
touch first-block-ran   # the first block is the quickstart: never run
${fence}

Text, and a block that is not shell:

${fence}
exit 9
${fence}

- a list item with an indented block:

  ${fence}sh
  candump -L can0 | build/dev/bin/hello --line-buffered
  build/dev/bin/hello one \\
    | grep -q 'hello-from-bin one'
  ${fence}

${fence}sh
# a comment line is not a command
sed 's/0.002/0.004/' config/rig.toml > my.toml
grep -q 0.004 my.toml && test ! -e first-block-ran
cat > made.txt <<'END'
hello
END
grep -q hello made.txt
test -e does-not-exist.toml
cmake --preset dev && ctest --preset dev
${fence}
EOF

out=$(bash "$HERE/test_readme.sh" "$WORK/src/README.md" "$WORK/bin" "$WORK/run" 2>&1)
rc=$?
echo "$out" | sed 's/^/  > /'
check "exits non-zero when a command fails" test "$rc" -ne 0
check "names the failed command" grep -qxF 'failed: test -e does-not-exist.toml' <<<"$out"
check "only that one failed" test "$(grep -c '^failed: ' <<<"$out")" -eq 1
check "skips the CAN command with its reason" \
  grep -qF 'because it needs a CAN interface (can0): hardware' <<<"$out"
check "skips the build with its reason" grep -qF 'because it builds or tests the whole project' <<<"$out"
check "counts" grep -qF '8 commands in the README'"'"'s examples: 6 run, 2 skipped, 1 failed' <<<"$out"
check "the non-shell block is not run" test "$(grep -c 'exit 9' <<<"$out")" -eq 0
check "the first block is not run" test ! -e "$WORK/run/tree/first-block-ran"
check "a here-document is one command" test -e "$WORK/run/tree/made.txt"
check "the checkout is not written to" test ! -e "$WORK/src/my.toml"
finish
