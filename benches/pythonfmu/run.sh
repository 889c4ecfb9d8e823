#!/usr/bin/env bash
# The PythonFMU comparison of docs/performance.md: builds the Python FMU of
# the same model, checks that both FMUs give the same outputs, and times the
# step of each from the same C host. Needs the built TransfemoralKnee.fmu
# (cargo run --release -p build-fmu), python3 with a shared libpython
# (PythonFMU embeds the interpreter) and a C compiler.
set -euo pipefail
cd "$(dirname "$0")/../.."
source benches/venv.sh
pinned_venv .venv-bench benches/pythonfmu/requirements.txt
exec .venv-bench/bin/python benches/pythonfmu/compare.py
