#!/usr/bin/env bash
# The final binary's paper51 and matte rows (CUDA and wgpu, naive, every pipeline, float
# and 8-bit) with the CUDA C++ peer in the same run, and paper51 at 2048x2048, 8 bounces.
logs="$1"; mkdir -p "$logs"; cd "$(dirname "$0")"
for f in .gl/*.deb; do [ -e "$f" ] && dpkg -x "$f" /; done; ldconfig 2>/dev/null || true
./strata devices | grep -q DiscreteGpu || export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
nvcc=$(command -v nvcc || ls /usr/local/cuda/bin/nvcc)
$nvcc -O3 -arch=sm_90 -o /tmp/megakernel peers/cuda/megakernel.cu
sel=(--backend cuda --backend wgpu --layout naive --pipeline split --pipeline fused --pipeline mega --rgb8 --reference-renders 1)
for s in paper51 matte; do
  ./strata bench scenes/$s.toml "${sel[@]}" --renders 20 --peer "cuda-megakernel=/tmp/megakernel" --json "$logs/$s.json" > "$logs/$s.txt" 2>&1
  echo "$s rc=$? $SECONDS s" >> "$logs/summary.txt"
done
./strata bench scenes/paper51.toml --backend cuda --backend wgpu --layout naive --pipeline fused --pipeline mega --rgb8 --bounces 8 \
  --sweep resolution --sweep-values 2048 --renders 10 --json "$logs/paper51-2048-b8.json" > "$logs/2048.txt" 2>&1
echo "2048 rc=$? $SECONDS s" >> "$logs/summary.txt"
