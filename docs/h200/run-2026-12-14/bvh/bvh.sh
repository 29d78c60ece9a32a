#!/usr/bin/env bash
# SPD's sphereflake at its own size (512x512) checked with the bvh layout on CUDA and wgpu,
# by the conditioned criterion where the plain one misses.
logs="$1"; mkdir -p "$logs"; cd "$(dirname "$0")"
f=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json; [ -f $f ] && export VK_DRIVER_FILES=$f
for n in 4 5 6; do
  ./strata scene balls --size $n -o /tmp/balls$n.toml
  /usr/bin/time -f "check balls$n: %e s" ./strata check /tmp/balls$n.toml --require-cuda --require-wgpu --layout bvh > "$logs/check-balls$n.txt" 2>&1
  echo "balls$n rc=$?" >> "$logs/summary.txt"
done
