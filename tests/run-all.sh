#!/usr/bin/env bash
# Runs every test of the project: formatting, lints, the Rust tests, the FMU
# build, and the Python tests (FMPy, scipy, Pinocchio) in a local virtual
# environment with pinned packages (.venv, created on first use).
set -euo pipefail
cd "$(dirname "$0")/.."

venv=.venv
requirements=tests/python/requirements.txt
stamp="$venv/.requirements"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if ! cmp -s "$requirements" "$stamp"; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements"
  cp "$requirements" "$stamp"
fi

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy -D warnings"
cargo clippy --quiet --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --quiet --workspace
echo "== python tests"
"$venv/bin/python" -m pytest -q tests/python
