#!/usr/bin/env bash
# The PythonFMU comparison of docs/performance.md: builds the Python FMU of
# the same model, checks that both FMUs give the same outputs, and times the
# step of each from the same C host. Needs the built TransfemoralKnee.fmu
# (cargo run --release -p build-fmu), python3 with a shared libpython
# (PythonFMU embeds the interpreter) and a C compiler.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=.venv-bench
requirements=benches/pythonfmu/requirements.txt
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! cmp -s "$requirements" "$venv/.requirements"; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements"
  cp "$requirements" "$venv/.requirements"
fi
exec "$venv/bin/python" benches/pythonfmu/compare.py
