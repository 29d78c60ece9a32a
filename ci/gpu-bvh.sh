#!/usr/bin/env bash
# The bvh layout on the GPU machine (docs/bvh.md): SPD's sphereflake at sizes 1 to 6
# generated here, `strata check` of each (the CPU sphere loop is left out above 10,000
# spheres; the f64 reference walks the bvh),
# bench of naive and bvh on CUDA and wgpu, and the hierarchy's build time on this
# machine's cores. Runs from a folder made by ci/package-gpu-check.sh:
#   bash DIR/gpu-bvh.sh [LOGDIR]   (scenes and logs go to LOGDIR, default /tmp/bvh)
set -uo pipefail
cd "$(dirname "$0")"
for f in .gl/*.deb; do [ -e "$f" ] && dpkg -x "$f" /; done; ldconfig 2>/dev/null || true
./strata devices | grep -q DiscreteGpu || export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
S=./strata
out="${1:-/tmp/bvh}"
mkdir -p "$out"
echo "== $(date -u +%FT%TZ) $(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null)"
for n in 1 2 3 4 5 6; do
  f="$out/balls$n.toml"
  $S scene balls --size $n -o "$f"
  echo "\$ strata info $f | tail -1"; $S info "$f" | tail -1
  # The naive layout tests every sphere for every ray: left out at 597,871 spheres.
  L=(--layout naive --layout bvh); C=(); [ $n = 6 ] && L=(--layout bvh) && C=(--layout bvh)
  echo "\$ strata check $f --require-cuda --require-wgpu ${C[*]}"; $S check "$f" --require-cuda --require-wgpu "${C[@]}"
  for b in cuda wgpu; do
    echo "\$ strata bench $f --backend $b ${L[*]} --renders 10"
    $S bench "$f" --backend $b "${L[@]}" --renders 10 2>/dev/null
  done
done
