#!/usr/bin/env bash
# The file-speed comparison of docs/performance.md: `knee evaluate` on a
# 1-million-row CSV beside pandas and polars reading and writing it, in a
# virtual environment with pinned versions (.venv-evaluate).
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=.venv-evaluate
requirements=benches/evaluate/requirements.txt
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! cmp -s "$requirements" "$venv/.requirements"; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements"
  cp "$requirements" "$venv/.requirements"
fi
exec "$venv/bin/python" benches/evaluate/compare.py "$@"
