#!/usr/bin/env bash
# docs/benchmarks.md on a machine without a GPU: `strata bench` of paper51 over every
# configuration that opens here (the reference, Algorithm 2, the layered CPU backend, wgpu
# on whatever adapter exists: lavapipe on a CPU-only machine), the three sweeps (reduced,
# so the CPU can finish them), the JSON into docs/bench/, then `strata report` into docs/.
# On a GPU machine use gpu-bench.sh (package-gpu-check.sh) and copy its LOGDIR/bench/*.json
# to docs/bench/ instead; then only the report step below is needed.
# Usage: ci/bench-cpu.sh [renders=30] [strata binary=target/release/strata]
# MACHINE_NOTE="..." is printed under the machine list (what the rows cannot tell).
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-30}
bin=${2:-target/release/strata}
[ -x "$bin" ] || cargo build --release -q
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
scene=scenes/paper51.toml
out=docs/bench
mkdir -p "$out"
rm -f "$out"/*.json
"$bin" bench $scene --configs all --renders "$n" --count --json "$out/paper51.json"
"$bin" bench $scene --backend cpu --backend wgpu --layout naive --renders 5 --reference-renders 1 \
  --sweep bounces --json "$out/sweep-bounces.json"
"$bin" bench $scene --backend cpu --renders 3 --reference-renders 1 \
  --sweep resolution --sweep-values 256,512,1024 --json "$out/sweep-resolution.json"
"$bin" bench $scene --backend cpu --renders 3 --reference-renders 1 \
  --sweep spheres --sweep-values 8,32,128,512 --json "$out/sweep-spheres.json"
rm -rf "$out/plots"
"$bin" report "$out"/*.json -o docs --plots bench/plots ${MACHINE_NOTE:+--machine-note "$MACHINE_NOTE"}
