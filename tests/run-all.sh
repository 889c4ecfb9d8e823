#!/usr/bin/env bash
# Runs every test of the project: formatting, lints, the Rust tests, the FMU
# build, the `fmi` crate importer, and the Python tests (FMPy, scipy,
# Pinocchio) in a local virtual environment with pinned packages (.venv).
# Installs what it needs: the Python packages, and libclang (Debian's
# libclang-dev, for the `fmi` crate's bindgen) when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s\n' "$*"; }

step "python virtual environment (.venv, pinned: tests/python/requirements.txt)"
venv=.venv
requirements=tests/python/requirements.txt
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if ! cmp -s "$requirements" "$venv/.requirements"; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements"
  cp "$requirements" "$venv/.requirements"
fi

step "libclang (for the fmi crate's bindgen)"
if ldconfig -p 2>/dev/null | grep -qE 'libclang(-[0-9.]+)?\.so'; then
  echo "found"
elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
  echo "installed libclang-dev"
else
  echo "libclang is missing: install it (Debian/Ubuntu: sudo apt-get install libclang-dev) and run again" >&2
  exit 1
fi

step "cargo fmt --check"
cargo fmt --all -- --check
cargo fmt --manifest-path tests/fmi-crate-importer/Cargo.toml -- --check

step "cargo clippy -D warnings"
cargo clippy --quiet --workspace --all-targets -- -D warnings

step "cargo test (workspace)"
cargo test --quiet --workspace

step "build the FMU (README's first command, without the demo)"
cargo run --quiet --release -p build-fmu -- --no-demo

step "the fmi crate imports the FMU"
CARGO_TARGET_DIR=target/fmi-crate-importer cargo test --quiet --manifest-path tests/fmi-crate-importer/Cargo.toml

step "python tests"
"$venv/bin/python" -m pytest -q tests/python
