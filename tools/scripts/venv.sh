# Sourced by the reference-data scripts: makes sure <repo>/.venv exists and holds the pinned
# PyPI packages. Set `pins` (name==version ...) and optionally `pip_extra` (extra pip
# arguments, e.g. --only-binary=:all:) before sourcing. Idempotent: the virtualenv is created
# only if missing, and pip runs only when a pin is not already installed. Sets $repo, $venv,
# $py.
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
venv="$repo/.venv"
if [[ ! -x "$venv/bin/python" ]]; then
  echo "creating virtualenv $venv" >&2
  python3 -m venv "$venv"
fi
py="$venv/bin/python"
if ! "$py" - "${pins[@]}" <<'PY'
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
then
  echo "installing ${pins[*]} into $venv" >&2
  "$py" -m pip install --disable-pip-version-check ${pip_extra[@]+"${pip_extra[@]}"} "${pins[@]}"
fi
