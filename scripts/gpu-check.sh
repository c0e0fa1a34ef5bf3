#!/usr/bin/env bash
# On a machine with a hardware GPU: build, run the benchmark, and hold the GPU path to the CPU
# path (quick.toml and one 20-minute class C ride at 120 km/h), in one command.
#   scripts/gpu-check.sh [OUT_DIR]      (results also saved as JSON under OUT_DIR, default out/gpu-check)
# Needs the Vulkan loader (libvulkan1) and the GPU's Vulkan driver; `ridesweep bench` names the
# adapter it found, so a run that fell back to lavapipe is visible in its first line.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/gpu-check}
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
cargo build --release --locked
./target/release/ridesweep bench --scenarios 1,64,1024,8192 --sim-s 2 --cpu-max 1024 | tee "$OUT/bench.txt"
./target/release/ridesweep bench --scenarios 1,64,1024,8192 --sim-s 2 --cpu-max 1024 --json > "$OUT/bench.json"
status=0
./target/release/ridesweep validate scenarios/quick.toml --quiet | tee "$OUT/validate-quick.txt" || status=1
./target/release/ridesweep validate scenarios/validate_long.toml --quiet | tee "$OUT/validate-long.txt" || status=1
exit $status
