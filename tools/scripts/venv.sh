# Sourced by the reference-data scripts: makes sure <repo>/.venv exists and holds the pinned
# PyPI packages of tools/python/requirements.txt. Idempotent: the virtualenv is created only if
# missing, and pip runs only when a pin is not already installed. Sets $repo, $venv, $py.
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
  "$py" -m pip install --disable-pip-version-check --only-binary=numpy,scipy,slycot,control,lcm,matplotlib \
    -r "$requirements"
fi
