#!/usr/bin/env bash
# Runs every test of the project: formatting, lints, the Rust tests, the FMU
# build, the `fmi` crate importer, and the Python tests (FMPy, scipy,
# Pinocchio) in a local virtual environment with pinned packages (.venv).
# Installs what it needs: the Python packages, and libclang (Debian's
# libclang-dev, for the `fmi` crate's bindgen) when it is missing.
#
# `--quick` runs the tier a change is checked with before the full run:
# formatting, lints, the generated files' staleness and the Rust unit tests
# (no FMU build, no cross platform, no Python), a few minutes with a warm
# build cache. CI (.ci/run) runs the full tier.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s\n' "$*"; }

if [ "${1:-}" = "--quick" ]; then
  step "quick: cargo fmt --check"
  cargo fmt --all -- --check
  step "quick: cargo clippy -D warnings"
  cargo clippy --quiet --workspace --all-targets -- -D warnings
  step "quick: generated files are current"
  cargo run --quiet --release -p build-fmu -- --check
  step "quick: the Rust unit tests (libraries and programs)"
  cargo test --quiet --workspace --lib --bins
  exit 0
elif [ -n "${1:-}" ]; then
  echo "usage: bash tests/run-all.sh [--quick]" >&2
  exit 2
fi

# A run from a clean clone writes about NEED_GB into target/, .venv and the
# tests' temporary folders (measured on 2026-12-24: target 4.3 GB and .venv
# 2.1 GB at the end, the free disk at most 7.0 GB lower during the run; the
# last lines of this script print the first two). Said first, so that a full
# disk is not read as a failing test.
need_gb=8
free_kb=$(df -Pk . | awk 'NR == 2 { print $4 }')
free_tmp_kb=$(df -Pk "${TMPDIR:-/tmp}" | awk 'NR == 2 { print $4 }')
step "disk: $((free_kb / 1048576)) GB free here, $((free_tmp_kb / 1048576)) GB in ${TMPDIR:-/tmp}"
if [ "$free_kb" -lt $((need_gb * 1048576)) ]; then
  echo "warning: a run from a clean clone needs about $need_gb GB; builds may fail with 'No space left on device'" >&2
fi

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

# The README's first command, before this script installs any linker: on a
# fresh machine it must install the cross linkers it needs by itself and
# package all three platforms. The committed generated files are checked
# first, so that the build (which rewrites stale ones) cannot hide them.
step "generated files are current; the README's first command builds every platform"
cargo run --quiet --release -p build-fmu -- --check
cargo run --quiet --release -p build-fmu
python3 - <<'PY'
import zipfile
names = set(zipfile.ZipFile("target/fmu/TransfemoralKnee.fmu").namelist())
wanted = {"binaries/linux64/TransfemoralKnee.so", "binaries/win64/TransfemoralKnee.dll",
          "binaries/aarch64-linux/TransfemoralKnee.so", "binaries/darwin64/TransfemoralKnee.dylib"}
missing = wanted - names
if missing:
    raise SystemExit(f"the README's first command did not package {sorted(missing)}")
print("TransfemoralKnee.fmu carries linux64, win64, aarch64-linux and darwin64")
PY

# Debian packages the tests need: installed when missing (as root, with apt).
apt_updated=
need_package() { # package, test command
  if eval "$2" >/dev/null 2>&1; then
    echo "$1: found"
  elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    [ -n "$apt_updated" ] || { apt-get update -qq; apt_updated=1; }
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$1" >/dev/null
    echo "$1: installed"
  else
    echo "$1 is missing: install it (Debian/Ubuntu: sudo apt-get install $1) and run again" >&2
    exit 1
  fi
}

step "system packages: libclang (fmi crate), mingw-w64 + Wine (win64), aarch64 gcc + qemu-user, valgrind, SUNDIALS (a CVODE master), libtbb12 (Ecos)"
need_package libclang-dev "ldconfig -p | grep -qE 'libclang(-[0-9.]+)?\.so'"
need_package gcc-mingw-w64-x86-64 "command -v x86_64-w64-mingw32-gcc"
need_package wine64 "test -x /usr/lib/wine/wine64 || command -v wine64"
need_package valgrind "command -v valgrind"
need_package libsundials-dev "test -f /usr/include/cvode/cvode.h"  # examples/c/cvode_me.c
need_package libtbb12 "ldconfig -p | grep -q libtbb.so.12"  # Ecos (ecospy)
need_package gcc-aarch64-linux-gnu "command -v aarch64-linux-gnu-gcc"
need_package qemu-user "command -v qemu-aarch64"
if ! command -v rustup >/dev/null; then
  echo "rustup is missing: the cross targets x86_64-pc-windows-gnu and aarch64-unknown-linux-gnu are needed" >&2
  exit 1
fi
for target in x86_64-pc-windows-gnu aarch64-unknown-linux-gnu; do
  rustup target list --installed | grep -qx "$target" || rustup target add "$target"
done

step "cargo fmt --check"
cargo fmt --all -- --check
cargo fmt --manifest-path tests/fmi-crate-importer/Cargo.toml -- --check

step "cargo clippy -D warnings"
cargo clippy --quiet --workspace --all-targets -- -D warnings

step "cargo test (workspace)"
cargo test --quiet --workspace

step "the fmi crate imports the FMU"
CARGO_TARGET_DIR=target/fmi-crate-importer cargo test --quiet --manifest-path tests/fmi-crate-importer/Cargo.toml

step "python tests"
"$venv/bin/python" -m pytest -q tests/python

step "fuzzing: every target for 20 s (fuzz/README.md)"
bash fuzz/run.sh 20

step "disk used by this run"
du -sh target .venv 2>/dev/null || true
