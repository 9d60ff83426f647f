#!/usr/bin/env bash
# Regenerate tests/data/dronecan_vectors.json (DroneCAN frames, fields, CRCs and float16
# conversions made by the PyPI `dronecan` package; see tools/python/make_dronecan_vectors.py) with the
# pinned version in <repo>/.venv, the virtualenv tools/scripts/make-reference-data.sh uses too.
# Idempotent: the virtualenv is created only if missing and pip runs only when the pinned
# version is not already installed. Extra arguments go to make_dronecan_vectors.py
# (e.g. --seed N, --count N). The C++ tests read the committed file; they need no Python.
set -euo pipefail

# The pinned version (tools/python/requirements.txt) is the one the committed JSON was
# generated with (its header records it too).
# shellcheck source=tools/scripts/venv.sh
source "$(dirname "${BASH_SOURCE[0]}")/venv.sh"
out="$repo/tests/data/dronecan_vectors.json"

mkdir -p "$(dirname "$out")"
"$py" "$repo/tools/python/make_dronecan_vectors.py" --out "$out" "$@"
