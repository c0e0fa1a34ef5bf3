#!/usr/bin/env bash
# Bounded fuzzing of the scenario parser (default 60 s): `scripts/fuzz.sh [SECONDS]`.
# cargo-fuzz needs nightly flags; RUSTC_BOOTSTRAP=1 lets the stable toolchain accept them.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_TO_RUN=${1:-60}
command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz
mkdir -p fuzz/corpus/scenario_parser
cp -n fuzz/corpus_seed/*.toml fuzz/corpus/scenario_parser/ 2>/dev/null || true
RUSTC_BOOTSTRAP=1 cargo fuzz run --release scenario_parser fuzz/corpus/scenario_parser -- \
    -max_total_time="$SECONDS_TO_RUN" -max_len=4096 -rss_limit_mb=4096
