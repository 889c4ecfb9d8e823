#!/usr/bin/env bash
# Builds the Python package's wheels into target/wheels/: abi3 (CPython 3.9
# and later), for this machine (manylinux2014 x86_64), or with
# --all-platforms also manylinux2014 aarch64, win_amd64 and macOS 11.0
# universal2 (x86_64 and arm64), like the FMUs' binaries. The Linux wheels
# are linked by zig against glibc 2.17; the Windows one by mingw-w64
# (x86_64-w64-mingw32-gcc: `cargo run --release -p build-fmu` installs it,
# as root, for the FMUs' DLLs), against python3.dll's import library that
# pyo3 generates; the macOS one by rustup's rust-lld against the libSystem
# stubs build-fmu puts in target/macos-link-stubs for the FMUs' dylibs.
# maturin and ziglang, pinned, come into the project's .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
pins() { grep -E "^($1)==" "$2"; }
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  $(pins maturin tests/python/requirements.txt) $(pins ziglang build-fmu/zig-requirements.txt)
# maturin runs zig as `python -m ziglang` with the python it finds first.
export PATH="$PWD/$venv/bin:$PATH"
build() {
  "$venv/bin/python" -m maturin build --quiet --release -m python/Cargo.toml -o target/wheels "$@"
}
build --zig --compatibility manylinux2014
if [ "${1:-}" = "--all-platforms" ]; then
  build --zig --compatibility manylinux2014 --target aarch64-unknown-linux-gnu
  if ! command -v x86_64-w64-mingw32-gcc >/dev/null; then
    echo "no x86_64-w64-mingw32-gcc: run cargo run --release -p build-fmu (it installs mingw-w64) or apt-get install gcc-mingw-w64-x86-64" >&2
    exit 1
  fi
  # zig's Windows link names the module's init by its dotted path; mingw's
  # names it as CPython looks for it (PyInit__native).
  CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc build --target x86_64-pc-windows-gnu
  stubs="$PWD/target/macos-link-stubs"
  if [ ! -f "$stubs/usr/lib/libSystem.tbd" ]; then
    echo "no macOS link stubs in $stubs: run cargo run --release -p build-fmu (it writes them for the FMUs' dylibs)" >&2
    exit 1
  fi
  rustup target add x86_64-apple-darwin aarch64-apple-darwin >/dev/null 2>&1 || true
  RUST_LLD="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin/rust-lld"
  export RUST_LLD
  for arch in X86_64 AARCH64; do
    export "CARGO_TARGET_${arch}_APPLE_DARWIN_LINKER=$PWD/python/macos-ld64.sh"
    export "CARGO_TARGET_${arch}_APPLE_DARWIN_RUSTFLAGS=-C linker-flavor=ld64.lld -C link-arg=-L$stubs/usr/lib -C link-arg=-dead_strip_dylibs"
  done
  SDKROOT="$stubs" MACOSX_DEPLOYMENT_TARGET=11.0 build --target universal2-apple-darwin
fi
