#!/usr/bin/env bash
# The macOS wheel's linker: rustup's rust-lld as ld64.lld ($RUST_LLD; rustc
# passes it -flavor darwin), with the cc-style -Wl,a,b arguments maturin
# gives (its install name) unwrapped, which ld64.lld does not take. Not
# zig's Mach-O linker: it ignores rustc's exported-symbol list (see
# build-fmu/src/toolchain.rs).
out=()
for a in "$@"; do
  if [[ $a == -Wl,* ]]; then
    IFS=, read -ra parts <<< "${a#-Wl,}"
    out+=("${parts[@]}")
  else
    out+=("$a")
  fi
done
exec "$RUST_LLD" "${out[@]}"
