#!/usr/bin/env bash
# Builds the Python package's wheel: target/wheels/transfemoral_knee-*.whl,
# abi3 (CPython 3.9 and later), manylinux2014 (glibc 2.17), linked by zig
# like the FMUs' Linux binaries. maturin and ziglang, pinned, come into the
# project's .venv (tests/python/requirements.txt, build-fmu/zig-requirements.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
pins() { grep -E "^($1)==" "$2"; }
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  $(pins maturin tests/python/requirements.txt) $(pins ziglang build-fmu/zig-requirements.txt)
# maturin runs zig as `python -m ziglang` with the python it finds first.
PATH="$PWD/$venv/bin:$PATH" "$venv/bin/python" -m maturin build --quiet --release \
  -m python/Cargo.toml --zig --compatibility manylinux2014 -o target/wheels "$@"
