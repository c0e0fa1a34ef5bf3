#!/usr/bin/env bash
# On a machine with a hardware GPU: build, run the benchmark for 1 … 65 536 scenarios and
# workgroup sizes 32 … 256, and hold the GPU path to the CPU path (quick.toml, and
# validate_long.toml's 20-minute class C rides), all in one command that writes one JSON.
#   scripts/gpu-check.sh [OUT_DIR]      (default out/gpu-check; writes OUT_DIR/gpu-check.json
#                                        and each part's JSON beside it)
# Needs: a Rust toolchain, the Vulkan loader (libvulkan1) and the GPU's Vulkan driver (on NVIDIA,
# the proprietary driver's Vulkan ICD). Exit 0: every validation passed; 1: a validation failed
# or could not run; 2: something it needs is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/gpu-check}
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1'; then
    echo "gpu-check: the Vulkan loader libvulkan.so.1 is missing (apt-get install libvulkan1)" >&2
    exit 2
fi
cargo build --release --locked
bin=./target/release/ridesweep
# GPU_CHECK_SIZES overrides the batch sizes (a smoke run on lavapipe: GPU_CHECK_SIZES=1,64);
# GPU_CHECK_WORKGROUPS the integrate pass's workgroup sizes, each timed at every batch size
# (bench.json's rows carry workgroup_size): the measurement that chooses the default, 64.
sizes=${GPU_CHECK_SIZES:-1,64,1024,8192,65536}
workgroups=${GPU_CHECK_WORKGROUPS:-32,64,128,256}
$bin bench --scenarios $sizes --workgroups $workgroups --sim-s 2 --cpu-max 1024 --json > "$OUT/bench.json"
adapter=$(grep -o '"adapter": *"[^"]*"' "$OUT/bench.json" | head -1 | sed 's/^"adapter": *"//; s/"$//' || true)
if [ -z "$adapter" ]; then
    echo "gpu-check: wgpu found no adapter; bench.json says why (gpu_error)" >&2
    exit 2
fi
case "$adapter" in
    *llvmpipe* | *lavapipe* | *Cpu*) echo "gpu-check: warning: the adapter is a software one ($adapter)" >&2 ;;
esac
status=0
$bin validate scenarios/quick.toml --quiet --json > "$OUT/validate-quick.json" || status=1
$bin validate scenarios/validate_long.toml --quiet --json > "$OUT/validate-long.json" || status=1
{
    printf '{"bench": '
    cat "$OUT/bench.json"
    for part in quick long; do
        printf ', "validate_%s": ' $part
        # A run that stopped with an error (exit 2) printed no JSON: null, and its message on stderr.
        if [ -s "$OUT/validate-$part.json" ]; then cat "$OUT/validate-$part.json"; else printf null; fi
    done
    printf ', "all_validations_passed": %s}\n' "$([ $status = 0 ] && echo true || echo false)"
} > "$OUT/gpu-check.json"
echo "gpu-check: $adapter; validations $([ $status = 0 ] && echo passed || echo FAILED); $OUT/gpu-check.json"
exit $status
