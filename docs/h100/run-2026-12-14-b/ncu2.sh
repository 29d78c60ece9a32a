#!/usr/bin/env bash
# ncu of the CUDA megakernel peer against strata's mega and fused bounce (paper51).
logs="$1"; mkdir -p "$logs"; cd "$(dirname "$0")"
ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu)
nvcc=$(command -v nvcc || ls /usr/local/cuda/bin/nvcc)
$nvcc -O3 -arch=sm_90 -o /tmp/megakernel peers/cuda/megakernel.cu
./strata export scenes/paper51.toml -o /tmp/p51.txt
S="--section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats --section InstructionStats --section SchedulerStats"
timeout 30 $ncu $S -k render -c 1 /tmp/megakernel /tmp/p51.txt /tmp/p.pfm /tmp/p.json 1 0 > "$logs/peer.txt" 2>&1
export STRATA_CUDA_GRAPH=0
timeout 30 $ncu $S -k mega -c 1 ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline mega -o /tmp/m.png > "$logs/mega.txt" 2>&1
timeout 30 $ncu $S -k regex:bounce_fused -c 4 ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline fused -o /tmp/f.png > "$logs/fused.txt" 2>&1
timeout 30 $ncu $S -k regex:shadows_naive -c 1 ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline split -o /tmp/s.png > "$logs/shadows.txt" 2>&1
