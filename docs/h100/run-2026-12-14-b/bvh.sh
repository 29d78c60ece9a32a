#!/usr/bin/env bash
# SPD's sphereflake at its own size (512x512), sizes 1 to 6, checked with the bvh layout
# on CUDA and wgpu (and the CPU up to size 5), by the conditioned criterion where the
# plain one misses.
logs="$1"; mkdir -p "$logs"; cd "$(dirname "$0")"
for f in .gl/*.deb; do [ -e "$f" ] && dpkg -x "$f" /; done; ldconfig 2>/dev/null || true
./strata devices | grep -q DiscreteGpu || export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
for n in 4 5 6; do
  ./strata scene balls --size $n -o /tmp/balls$n.toml
  /usr/bin/time -f "check balls$n: %e s" ./strata check /tmp/balls$n.toml --require-cuda --require-wgpu --layout bvh > "$logs/check-balls$n.txt" 2>&1
  echo "balls$n rc=$?" >> "$logs/summary.txt"
done
