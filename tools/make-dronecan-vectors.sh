#!/usr/bin/env bash
# Regenerate tests/data/dronecan_vectors.json (DroneCAN frames, fields, CRCs and float16
# conversions made by the PyPI `dronecan` package; see tools/make_dronecan_vectors.py) with the
# pinned version in <repo>/.venv, the virtualenv tools/make-reference-data.sh uses too.
# Idempotent: the virtualenv is created only if missing and pip runs only when the pinned
# version is not already installed. Extra arguments go to make_dronecan_vectors.py
# (e.g. --seed N, --count N). The C++ tests read the committed file; they need no Python.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$repo/.venv"
out="$repo/tests/data/dronecan_vectors.json"

# The version the committed JSON was generated with (its header records it too).
pins=(dronecan==1.0.27)

if [[ ! -x "$venv/bin/python" ]]; then
  echo "creating virtualenv $venv" >&2
  python3 -m venv "$venv"
fi
py="$venv/bin/python"

pins_satisfied() {
  "$py" - "${pins[@]}" <<'PY'
import sys
from importlib.metadata import version, PackageNotFoundError
for pin in sys.argv[1:]:
    name, want = pin.split("==")
    try:
        if version(name) != want:
            sys.exit(1)
    except PackageNotFoundError:
        sys.exit(1)
PY
}

if ! pins_satisfied; then
  echo "installing ${pins[*]} into $venv" >&2
  "$py" -m pip install --disable-pip-version-check "${pins[@]}"
fi

mkdir -p "$(dirname "$out")"
"$py" "$repo/tools/make_dronecan_vectors.py" --out "$out" "$@"
