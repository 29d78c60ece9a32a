#!/usr/bin/env bash
# The paper's benchmark on a GPU machine, from the folder ci/package-gpu-check.sh makes
# (or a checkout after `cargo build --release`), in one command:
#
#   bash gpu-bench.sh LOGDIR
#
# Steps, each logged to LOGDIR/<step>.log and summed up in LOGDIR/summary.txt; a step
# that fails is noted and the rest still run:
#   1. device: nvidia-smi, nvcc --version, python3/torch versions
#   2. peers: nvcc -O3 -arch=sm_90 of peers/cuda/megakernel.cu and peers/cuda/floor.cu;
#      floor measures the GPU's FP32 rate and bandwidth (LOGDIR/floor.json)
#   3. bench: `strata bench` of every configuration (RENDERS renders) of paper51, every
#      pipeline and accumulation, with the floor counts, the floor and the peers (CUDA
#      megakernel, PyTorch wavefront), and paper51 at 2048x2048 with 8 bounces (the
#      large-frame target: wall against device); then the savings, each with its image check: the
#      plan's (--tolerance, --specialise), --compact, --precision
#   4. sweeps on paper51: bounces, resolution, spheres, and SPD's sphereflake at 1024x1024
#      (LOGDIR/bench/sweep-*.json)
#   5. every other scene in scenes/, every configuration, with the peers
#   6. report: `strata report LOGDIR/bench/*.json -o LOGDIR/report` (markdown + plots);
#      to update the docs, copy LOGDIR/bench/*.json to docs/bench/ and run
#      `strata report docs/bench/*.json -o docs --plots bench/plots`.
# Options by environment: RENDERS (30), OTHER_RENDERS (RENDERS: every row but paper51's
# table), SWEEP_RENDERS (10), ARCH (sm_90), NO_WGPU=1, SKIP_SWEEPS=1, ONLY_SWEEPS=1 (steps
# 4 and 6 alone), STEP_BUDGET_S (the seconds steps 1-5 may take together; steps past it
# are SKIPPED, the report still runs). Exit status 1 when any step failed.
set -uo pipefail

[ $# -ge 1 ] || { echo "usage: $0 LOGDIR" >&2; exit 2; }
logs="$1"
mkdir -p "$logs/bench"
logs="$(cd "$logs" && pwd)"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ -x "$here/strata" ]; then
  root="$here"; strata="${STRATA_BIN:-$here/strata}"; peers="$here/peers"
else
  root="$(cd "$here/.." && pwd)"; strata="${STRATA_BIN:-$root/target/release/strata}"; peers="$root/bench/peers"
fi
scenes_dir="$root/scenes"
renders="${RENDERS:-30}"
other_renders="${OTHER_RENDERS:-$renders}"
sweep_renders="${SWEEP_RENDERS:-10}"
arch="${ARCH:-sm_90}"
. "$here/gpu-steps.sh"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
[ -d "$root/fonts" ] && export STRATA_PLOT_FONT="${STRATA_PLOT_FONT:-$(ls "$root"/fonts/*.ttf | head -1)}"

# wgpu's Vulkan loader.
[ "${NO_WGPU:-0}" != 1 ] && vulkan_loader

# 1. device
{ nvidia-smi; nvcc --version; python3 -c 'import torch; print("torch", torch.__version__, torch.cuda.is_available())'; "$strata" --version; "$strata" devices; } \
  >"$logs/device.log" 2>&1 || note "NOTE    device: some of nvidia-smi/nvcc/torch missing (see device.log)"

# 2. peers
nvcc="$(command -v nvcc || ls /usr/local/cuda/bin/nvcc 2>/dev/null || true)"
peer_args=()
floor_args=()
mkdir -p "$logs/peers"
if [ -n "$nvcc" ]; then
  if step build-megakernel "$nvcc" -O3 -arch="$arch" -o "$logs/peers/megakernel" "$peers/cuda/megakernel.cu"; then
    peer_args+=(--peer "cuda-megakernel=$logs/peers/megakernel")
  fi
  if step build-floor "$nvcc" -O3 -arch="$arch" -o "$logs/peers/floor" "$peers/cuda/floor.cu" \
     && step floor sh -c "'$logs/peers/floor' > '$logs/floor.json'"; then
    cat "$logs/floor.json" >>"$logs/floor.log"
    floor_args=(--floor "$logs/floor.json")
  fi
else
  note "SKIPPED peers-cuda: no nvcc"; status=1
fi
if python3 -c 'import torch' 2>/dev/null; then
  peer_args+=(--peer "torch-wavefront=python3 $peers/torch/wavefront.py")
else
  note "SKIPPED peer-torch: python3 has no torch"; status=1
fi

# 3. bench: paper51 with the peers and the floor, then the other scenes. Every backend
# is named, so one that cannot be opened fails the step instead of being skipped.
paper="$scenes_dir/paper51.toml"
all_sel=(--algorithm naive --algorithm layered --backend cpu --backend cuda --pipeline split --pipeline fused --rgb8)
[ "${NO_WGPU:-0}" != 1 ] && all_sel+=(--backend wgpu)
paper_sel=("${all_sel[@]}" --pipeline mega --accumulate stack --accumulate forward)
if [ -f "$paper" ] && [ "${ONLY_SWEEPS:-0}" != 1 ]; then
  step bench-paper51 "$strata" bench "$paper" "${paper_sel[@]}" --renders "$renders" --count \
    "${floor_args[@]}" "${peer_args[@]}" --json "$logs/bench/paper51.json"
  # The fast-frames target of a large frame: 2048x2048 with 8 bounces, wall against device
  # (float and 8-bit, split and fused, each GPU backend; no reference at that size).
  big_sel=(--backend cuda --layout naive --pipeline split --pipeline fused --rgb8)
  [ "${NO_WGPU:-0}" != 1 ] && big_sel+=(--backend wgpu)
  step bench-paper51-2048-b8 "$strata" bench "$paper" "${big_sel[@]}" --bounces 8 \
    --sweep resolution --sweep-values 2048 --renders "$other_renders" \
    --json "$logs/bench/paper51-2048-b8.json"
fi

# 3b. the plan's savings (issue 10.1), each with its image check: the bounce cut-off
# (--tolerance 0 = exact vs render's default) where it cuts (mirrors at 100 bounces), and
# the specialised kernels against the general ones where they leave something out
# (single: no specular sphere, its light's shadow rays test the own sphere only; no_lights:
# no lights; specular: one of its lights is proved blocked only by the hit's own sphere).
if [ "${ONLY_SWEEPS:-0}" != 1 ]; then
  plan_sel=(--backend cpu --backend cuda --layout naive --layout hybrid --pipeline split --pipeline fused)
  [ "${NO_WGPU:-0}" != 1 ] && plan_sel+=(--backend wgpu)
  [ -f "$scenes_dir/mirrors.toml" ] && step bench-plan-cut "$strata" bench "$scenes_dir/mirrors.toml" \
    "${plan_sel[@]}" --bounces 100 --tolerance 0,0.00196078431372549 --renders "$other_renders" \
    --json "$logs/bench/plan-cut.json"
  for n in single no_lights specular; do
    [ -f "$scenes_dir/$n.toml" ] && step "bench-plan-specialise-$n" "$strata" bench "$scenes_dir/$n.toml" \
      "${plan_sel[@]}" --specialise on,off --renders "$other_renders" --json "$logs/bench/plan-specialise-$n.json"
  done
fi

# 3c. --compact off against on where most rays die (sparse, matte) and where few do
# (paper51, mirrors), split and fused (what `render` runs by default on CUDA): the same
# image, so the rows differ in time only.
compact_sel=(--backend cpu --backend cuda --layout naive --layout hybrid --layout bvh --pipeline split
  --pipeline fused --compact off --compact on)
[ "${NO_WGPU:-0}" != 1 ] && compact_sel+=(--backend wgpu)
for n in sparse matte paper51 mirrors; do
  [ "${ONLY_SWEEPS:-0}" = 1 ] && break
  s="$scenes_dir/$n.toml"
  [ -f "$s" ] || { note "SKIPPED bench-compact-$n: no $s"; status=1; continue; }
  step "bench-compact-$n" "$strata" bench "$s" "${compact_sel[@]}" --renders "$other_renders" \
    --json "$logs/bench/compact-$n.json"
done

# 3d. --precision f32 against f64 (the sphere test in f64) where f32 suffices (paper51)
# and where it does not (the radius-1e4 walls): the cost of f64 and what it buys.
walls="$scenes_dir/stress/walls_b16.toml"
if [ "${ONLY_SWEEPS:-0}" != 1 ] && [ -f "$walls" ]; then
  precision_sel=(--backend cuda --layout naive --layout bvh --precision f32 --precision f64)
  [ "${NO_WGPU:-0}" != 1 ] && precision_sel+=(--backend wgpu)
  step bench-precision "$strata" bench "$paper" "$walls" "${precision_sel[@]}" --renders "$other_renders" \
    --json "$logs/bench/precision.json"
fi

# 4. sweeps on paper51 (the GPU backends and the layered CPU; the reference where it fits)
if [ -f "$paper" ] && [ "${SKIP_SWEEPS:-0}" != 1 ]; then
  gpu_sel=(--backend cuda --backend cpu --layout naive --layout incremental --layout hybrid)
  # The sphere sweep also sets wgpu's --layout auto threshold (and every backend's bvh).
  sphere_sel=("${gpu_sel[@]}" --layout bvh)
  [ "${NO_WGPU:-0}" != 1 ] && sphere_sel+=(--backend wgpu)
  step sweep-bounces "$strata" bench "$paper" "${gpu_sel[@]}" --renders "$sweep_renders" --reference-renders 1 \
    --sweep bounces --json "$logs/bench/sweep-bounces.json"
  step sweep-resolution "$strata" bench "$paper" "${gpu_sel[@]}" --renders "$sweep_renders" --reference-renders 1 \
    --sweep resolution --json "$logs/bench/sweep-resolution.json"
  step sweep-spheres "$strata" bench "$paper" "${sphere_sel[@]}" --renders "$sweep_renders" --reference-renders 1 \
    --sweep spheres --json "$logs/bench/sweep-spheres.json"
  # SPD's sphereflake at 1024x1024 (issue 12): every layout up to 66,430 spheres, the
  # bvh alone at 597,871 (the others test every sphere for every ray: minutes a frame).
  big="$logs/paper51_1024.toml"
  sed -e 's/^width = .*/width = 1024/' -e 's/^height = .*/height = 1024/' "$paper" >"$big"
  balls_sel=(--backend cuda --layout naive --layout hybrid --layout bvh)
  [ "${NO_WGPU:-0}" != 1 ] && balls_sel+=(--backend wgpu)
  step sweep-balls "$strata" bench "$big" "${balls_sel[@]}" --renders "$sweep_renders" --reference-renders 1 \
    --sweep balls --sweep-values 1,2,3,4,5 --json "$logs/bench/sweep-balls.json"
  balls_big=(--backend cuda --layout bvh)
  [ "${NO_WGPU:-0}" != 1 ] && balls_big+=(--backend wgpu)
  step sweep-balls6 "$strata" bench "$big" "${balls_big[@]}" --renders "$sweep_renders" --reference-renders 1 \
    --sweep balls --sweep-values 6 --json "$logs/bench/sweep-balls6.json"
fi

# 5. the other scenes, every configuration, with the peers
for s in "$scenes_dir"/*.toml; do
  n="$(basename "$s" .toml)"
  [ "$n" = paper51 ] || [ "${ONLY_SWEEPS:-0}" = 1 ] && continue
  step "bench-$n" "$strata" bench "$s" "${all_sel[@]}" --renders "$other_renders" --count \
    "${floor_args[@]}" "${peer_args[@]}" --json "$logs/bench/$n.json"
done

# 6. report (outside the step budget: it turns whatever JSON was written into tables)
step_budget=0
if ls "$logs"/bench/*.json >/dev/null 2>&1; then
  step report "$strata" report "$logs"/bench/*.json -o "$logs/report"
else
  note "SKIPPED report: no bench JSON"; status=1
fi
note "gpu-bench: $( [ $status -eq 0 ] && echo all passed || echo some steps failed ) (logs in $logs)"
exit $status
