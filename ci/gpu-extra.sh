#!/usr/bin/env bash
# Larger configurations than the paper's, on the GPU machine: bench (CUDA layouts, wgpu)
# of scenes/extra/*.toml, and an 8192x8192 paper51 rendered on both backends and
# compared with each other. Runs from a folder made by ci/package-gpu-check.sh:
#   bash DIR/gpu-extra.sh        (prints everything; nothing is written but /tmp/*.p?m)
set -uo pipefail
cd "$(dirname "$0")"
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
./strata devices | grep -q DiscreteGpu || export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
S=./strata
L=(--layout naive --layout incremental --layout hybrid)
echo "== $(date -u +%FT%TZ) $(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader)"
for s in extra/paper51_2048_b8.toml extra/spheres1000.toml; do
  echo "\$ strata bench $s --backend cuda ${L[*]} --renders 10"; $S bench $s --backend cuda "${L[@]}" --renders 10
  echo "\$ strata bench $s --backend wgpu ${L[*]} --renders 10"; $S bench $s --backend wgpu "${L[@]}" --renders 10 2>/dev/null
done
for b in cuda wgpu; do
  echo "\$ time strata render extra/paper51_8192.toml --backend $b -o /tmp/$b.png --float-out /tmp/$b.pfm"
  TIMEFORMAT="%R s wall"; time $S render extra/paper51_8192.toml --backend $b -o /tmp/$b.png --float-out /tmp/$b.pfm
done
echo "\$ strata compare /tmp/wgpu.pfm /tmp/cuda.pfm"; $S compare /tmp/wgpu.pfm /tmp/cuda.pfm
