#!/usr/bin/env bash
# The README's examples, run the way a new user runs them after its first command (ctest
# "cli_readme").
#   usage: test_readme.sh <README.md> <bin directory of the build under test> <scratch directory>
# Every shell command of the README's ```sh blocks after the first block (the first is
# tools/quickstart itself, which builds what the others use) is run with bash -o pipefail in a
# scratch copy of the source tree, with build/dev/bin/ replaced by the given bin directory.
# A command is one line, or several joined by a trailing backslash or by an open construct (a
# quote, a here-document, a loop) that bash would keep reading. Commands that need what a test
# cannot have are recognised and skipped, each with its reason printed:
#   - a CAN interface (can0, vcan0, ...): hardware;
#   - cmake / ctest: a build of the whole project, which this test runs inside of;
#   - tools/quickstart, apt-get, sudo, tools/scripts/venv.sh: installing packages;
#   - .venv/bin/...: the checkout's venv (tools/scripts/venv.sh; `tools/quickstart test` makes
#     it), when it is not there. When it is, .venv/bin/ is replaced by the checkout's.
# Each command runs in a private network namespace (tests/support/in_netns.sh: loopback with
# the multicast route) where one can be made, so the examples that publish or record LCM over
# UDP multicast stay inside it; lqdg-log record runs the build's lqdg-log-record.
# The script fails naming every command that failed, and also if it found no command to run
# (the blocks would no longer be recognised). Needs bash, coreutils and tar.
set -u

README=${1:?README.md}
BIN=${2:?bin directory of the build under test}
WORK=${3:?scratch directory}

ROOT=$(cd "$(dirname "$README")" && pwd)
BIN=$(cd "$BIN" && pwd)
TREE="$WORK/tree"
rm -rf "$WORK"
mkdir -p "$TREE"
# The scratch copy: the source tree without build trees, caches or outputs, so a command may
# write files (my.toml, sil-out/) without touching the checkout.
tar -C "$ROOT" --exclude=./build --exclude=./.git --exclude=./.venv --exclude=./sil-out \
  -cf - . | tar -C "$TREE" -xf - || { echo "FAIL cannot copy $ROOT to $TREE"; exit 1; }

# Prints why a command must be skipped, or nothing.
skip_reason() {
  local cmd=$1 first can_interface='(^|[^[:alnum:]_./-])v?can[0-9]+([^[:alnum:]_]|$)'
  first=${cmd%% *}
  if [[ $cmd =~ $can_interface ]]; then
    echo "needs a CAN interface (${BASH_REMATCH[0]//[^[:alnum:]]/}): hardware"
  elif [[ $first == cmake || $first == ctest ]]; then
    echo "builds or tests the whole project; this test runs inside such a build"
  elif [[ $cmd == *tools/quickstart* || $first == sudo || $first == apt-get || $first == apt ]]; then
    echo "installs packages and builds (the README's first command)"
  elif [[ $cmd == *tools/scripts/venv.sh* ]]; then
    echo "installs PyPI packages into the checkout's .venv (tools/quickstart test does)"
  elif [[ $cmd == *.venv/bin/* && ! -x $ROOT/.venv/bin/lqdg-log ]]; then
    echo "needs the checkout's venv with lqdg-log (tools/scripts/venv.sh), which is not there"
  fi
}

# Whether bash would stop reading after this text (no open quote, here-document or loop).
complete() {
  local err
  err=$(bash -n -c "$1" 2>&1) && [[ -z $err ]]
}

commands=()
block=0
in_block=0
lang=""
indent=""
buf=""
lineno=0
bad_readme=()
while IFS= read -r line || [[ -n $line ]]; do
  lineno=$((lineno + 1))
  if ((in_block == 0)); then
    if [[ $line =~ ^([[:space:]]*)\`\`\`([[:alnum:]_-]*)[[:space:]]*$ ]]; then
      in_block=1
      indent=${BASH_REMATCH[1]}
      lang=${BASH_REMATCH[2]}
      [[ $lang == sh ]] && block=$((block + 1))
    fi
    continue
  fi
  if [[ $line =~ ^[[:space:]]*\`\`\`[[:space:]]*$ ]]; then
    in_block=0
    if [[ -n $buf ]]; then
      bad_readme+=("README.md:$lineno: block ends inside a command: $buf")
      buf=""
    fi
    continue
  fi
  [[ $lang == sh && $block -gt 1 ]] || continue
  line=${line#"$indent"}
  if [[ -z $buf ]]; then
    [[ $line =~ ^[[:space:]]*(#.*)?$ ]] && continue  # blank or comment-only
    buf=$line
  else
    buf+=$'\n'"$line"
  fi
  [[ $buf == *\\ ]] && continue  # continued on the next line
  complete "$buf" || continue
  commands+=("$buf")
  buf=""
done <"$README"

# A private network namespace per command where one can be made (else the host's network).
netns=()
if bash "$ROOT/tests/support/in_netns.sh" true >/dev/null 2>&1; then
  netns=(bash "$ROOT/tests/support/in_netns.sh")
else
  echo "note: no private network namespace here: the commands run in the host's network"
fi
ran=0
skipped=0
failed=()
n=0
for cmd in "${commands[@]}"; do
  n=$((n + 1))
  reason=$(skip_reason "$cmd")
  if [[ -n $reason ]]; then
    echo "skip $cmd"
    echo "     because it $reason"
    skipped=$((skipped + 1))
    continue
  fi
  run=${cmd//build\/dev\/bin\//$BIN/}
  run=${run//.venv\/bin\//$ROOT/.venv/bin/}
  echo "run  $cmd"
  out="$WORK/command-$n.log"
  (cd "$TREE" && LQDG_LOG_RECORD="$BIN/lqdg-log-record" timeout 300 "${netns[@]}" \
     bash -o pipefail -c "$run") >"$out" 2>&1
  rc=$?
  ran=$((ran + 1))
  if ((rc == 0)); then
    echo "ok   (exit 0, $(wc -l <"$out") lines of output)"
  else
    echo "FAIL exit $rc; the last lines of its output:"
    tail -n 20 "$out" | sed 's/^/     | /'
    failed+=("$cmd")
  fi
done

for b in "${bad_readme[@]}"; do
  echo "FAIL $b"
  failed+=("$b")
done
echo "${#commands[@]} commands in the README's examples: $ran run, $skipped skipped, ${#failed[@]} failed"
if ((ran == 0)); then
  echo "FAIL no command was run: are the README's \`\`\`sh blocks still there?"
  exit 1
fi
if ((${#failed[@]} > 0)); then
  for f in "${failed[@]}"; do echo "failed: $f"; done
  exit 1
fi
exit 0
