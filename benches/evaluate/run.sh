#!/usr/bin/env bash
# The file-speed comparison of docs/performance.md: `knee evaluate` on a
# 1-million-row CSV beside pandas and polars reading and writing it, in a
# virtual environment with pinned versions (.venv-evaluate).
set -euo pipefail
cd "$(dirname "$0")/../.."
source benches/venv.sh
pinned_venv .venv-evaluate benches/evaluate/requirements.txt
exec .venv-evaluate/bin/python benches/evaluate/compare.py "$@"
