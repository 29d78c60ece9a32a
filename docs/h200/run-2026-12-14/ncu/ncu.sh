#!/usr/bin/env bash
# ncu of one paper51 render per pipeline (new build): each kernel's duration, SM/memory
# throughput, registers, occupancy and warp stalls.
logs="$1"; mkdir -p "$logs"; cd "$(dirname "$0")"
ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu)
export STRATA_CUDA_GRAPH=0
for p in fused mega split; do
  timeout 15 "$ncu" --section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats -c 12 \
    ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline $p -o "$logs/$p.png" > "$logs/ncu-$p.txt" 2>&1
  echo "ncu $p rc=$?" >> "$logs/summary.txt"
done
