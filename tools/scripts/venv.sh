# Sourced by the reference-data scripts and by `tools/quickstart test`: makes sure <repo>/.venv
# exists, holds the pinned PyPI packages of tools/python/requirements.txt (binary wheels only:
# no compiler, no sdist builds), and the project's own package lqdg-tools (tools/python:
# lqdg-log, with the LCM Python types generated from lcm/*.lcm). Idempotent: the virtualenv is
# created only if missing, pip runs only when a pin is not installed, and lqdg-tools is
# reinstalled only when its sources or lcm/*.lcm changed (their sha256 is kept in
# .venv/lqdg-tools.sha256). Sets $repo, $venv, $py. 30-90 s the first time (network, about 110 MB
# of wheels; 64 s and 88 s measured on the 2-core machine at load averages of 10 and 15), well
# under 1 s after that.
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
venv="$repo/.venv"
requirements="$repo/tools/python/requirements.txt"
if [[ ! -x "$venv/bin/python" ]]; then
  echo "creating virtualenv $venv" >&2
  python3 -m venv "$venv"
fi
py="$venv/bin/python"
if ! "$py" - "$requirements" <<'PY'
import sys
from importlib.metadata import version, PackageNotFoundError
for line in open(sys.argv[1]):
    pin = line.split("#", 1)[0].strip()
    if not pin:
        continue
    name, want = pin.split("==")
    try:
        if version(name) != want:
            sys.exit(1)
    except PackageNotFoundError:
        sys.exit(1)
PY
then
  echo "installing $requirements into $venv" >&2
  "$py" -m pip install --disable-pip-version-check -q --only-binary=:all: -r "$requirements"
fi
# lqdg-tools: built from a copy of its sources, so that no build/ or *.egg-info lands in the
# checkout (setup.py runs lcm-gen on $LQDG_LCM_DIR).
lqdg_tools_sum=$(cd "$repo" && cat tools/python/pyproject.toml tools/python/setup.py lcm/*.lcm \
  $(find tools/python -path '*/lqdg_*' -name '*.py' -not -path '*/__pycache__/*' | sort) |
  sha256sum | cut -d' ' -f1)
if [[ "$(cat "$venv/lqdg-tools.sha256" 2>/dev/null)" != "$lqdg_tools_sum" ]] ||
   [[ ! -x "$venv/bin/lqdg-log" ]]; then
  echo "installing lqdg-tools (tools/python) into $venv" >&2
  lqdg_tools_src=$(mktemp -d)
  cp -r "$repo/tools/python/pyproject.toml" "$repo/tools/python/setup.py" "$lqdg_tools_src/"
  find "$repo/tools/python" -mindepth 1 -maxdepth 1 -type d -name 'lqdg_*' \
    -exec cp -r {} "$lqdg_tools_src/" \;
  if LQDG_LCM_DIR="$repo/lcm" LQDG_REPO="$repo" "$py" -m pip install --disable-pip-version-check -q --no-deps \
       --force-reinstall "$lqdg_tools_src"; then
    echo "$lqdg_tools_sum" >"$venv/lqdg-tools.sha256"
  else
    rm -rf "$lqdg_tools_src"
    echo "venv.sh: installing lqdg-tools failed" >&2
    return 1 2>/dev/null || exit 1
  fi
  rm -rf "$lqdg_tools_src"
fi
