#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 20): the readers (C3D,
# OpenSim's .trc/.mot/.sto/ExternalLoads, .osim, the text tables and a
# GaitPlayback record), the FMUs' serialized states and their call
# sequences. libFuzzer needs a nightly toolchain and cargo-fuzz: both are
# installed when missing (rustup; cargo install, pinned). The corpus grows
# in target/fuzz-corpus/<target> (not committed); fuzz/seeds/<target> and
# the project's data files seed it (fuzz/make_seeds.py writes the saved
# states of fuzz/seeds/fmu_state from the built FMUs). A finding stops the run with its input
# in fuzz/artifacts/<target>/: keep it as a regression seed once fixed.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-20}"
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
if ! cargo fuzz --version >/dev/null 2>&1; then
  cargo install --locked cargo-fuzz@0.13.2
fi
cargo +nightly fuzz build -O
declare -A extra=(
  [c3d]="../data/c3d-samples"
  [osim]="../data/opensim-subject01"
)
for target in c3d opensim osim text_table fmu_state call_sequence; do
  corpus="../target/fuzz-corpus/$target"
  mkdir -p "$corpus"
  seeds=()
  [ -d "seeds/$target" ] && seeds+=("seeds/$target")
  [ -n "${extra[$target]:-}" ] && seeds+=("${extra[$target]}")
  echo "fuzz $target for ${seconds} s"
  # libFuzzer's status is cargo fuzz's: a finding is a non-zero exit.
  set +e
  cargo +nightly fuzz run -O "$target" "$corpus" "${seeds[@]}" -- \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 2>&1 |
    grep -E '^(Done|stat::number_of_executed_units|stat::peak_rss_mb|INFO: seed corpus)|ERROR|panicked|SUMMARY'
  status=${PIPESTATUS[0]}
  set -e
  if [ "$status" != 0 ]; then
    echo "fuzz $target found an input that fails (exit $status): see fuzz/artifacts/$target/" >&2
    exit 1
  fi
done
