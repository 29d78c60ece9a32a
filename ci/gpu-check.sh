#!/usr/bin/env bash
# The whole GPU check in one command, for a machine with an NVIDIA GPU and prebuilt
# binaries (no cargo needed there):
#
#   ci/gpu-check.sh LOGDIR
#
# Binaries: a folder made by ci/package-gpu-check.sh (this script beside `strata`,
# `tests/`, `scenes/`), or a checkout after `cargo build --release` and
# `cargo test --release --no-run` (target/release/strata, target/release/deps/*).
# Override with STRATA_BIN=path and TEST_BINS="path ...".
#
# Steps, each logged to LOGDIR/<step>.log and summed up in LOGDIR/summary.txt:
#   1. device: nvidia-smi, compute-sanitizer --version
#   2. tests: every test binary with --include-ignored (the GPU tests are #[ignore]d so
#      that CI, which has no GPU, counts them as skipped)
#   3. check: `strata check --require-cuda --require-wgpu` on every scene in scenes/ and scenes/glass/
#      (CUDA and wgpu, every layout, against the f64 reference and each other)
#   4. bench: `strata bench` of paper51, 30 renders per layout on CUDA and on wgpu, and
#      the CPU baselines (recursive f64, layered CPU) on the same machine
#   5. sanitizer: compute-sanitizer memcheck (and racecheck of the shared-memory
#      layouts) on one render per layout
# wgpu needs a Vulkan loader: where the machine has none, put Debian's libvulkan1, libegl1
# and libglvnd0 .debs in a `.gl/` folder beside this script or at the checkout's root (the
# device README's recipe) and they are unpacked into / first. NO_WGPU=1 leaves wgpu out.
# Exit status: 0 when every step passed, 1 when any failed; a step that could not run
# is reported SKIPPED in the summary and also makes the status 1 (nothing passes by
# being skipped).
set -uo pipefail

[ $# -ge 1 ] || { echo "usage: $0 LOGDIR" >&2; exit 2; }
logs="$1"
mkdir -p "$logs"
logs="$(cd "$logs" && pwd)"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

if [ -x "$here/strata" ]; then            # a packaged folder
  root="$here"
  strata="${STRATA_BIN:-$here/strata}"
  tests="${TEST_BINS:-$(ls "$here"/tests/* 2>/dev/null)}"
else                                      # ci/ of a checkout
  root="$(cd "$here/.." && pwd)"
  strata="${STRATA_BIN:-$root/target/release/strata}"
  tests="${TEST_BINS:-$(find "$root/target/release/deps" -maxdepth 1 -type f -executable \
    \( -name 'strata_tests-*' -o -name 'layouts-*' -o -name 'cuda-*' -o -name 'analytic-*' \) 2>/dev/null)}"
fi
scenes_dir="$root/scenes"
export STRATA_SCENES="$scenes_dir"   # for the test binaries built elsewhere
. "$here/gpu-steps.sh"

# 0. Vulkan for wgpu
wgpu_flag=--require-wgpu
if [ "${NO_WGPU:-0}" = 1 ]; then
  wgpu_flag=""
else
  vulkan_loader
fi

# 1. device
{ nvidia-smi; nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv; } >"$logs/device.log" 2>&1 \
  || skipped device "nvidia-smi failed (see device.log)"
sanitizer="$(command -v compute-sanitizer || ls /usr/local/cuda/bin/compute-sanitizer 2>/dev/null || true)"
[ -n "$sanitizer" ] && "$sanitizer" --version >>"$logs/device.log" 2>&1
[ -x "$strata" ] || { skipped all "no strata binary at $strata"; exit 1; }
"$strata" --version >>"$logs/device.log" 2>&1
"$strata" devices >>"$logs/device.log" 2>&1

# 2. tests
if [ -z "$tests" ]; then
  skipped tests "no test binaries found"
else
  for t in $tests; do
    step "test-$(basename "$t" | sed 's/-[0-9a-f]\{16\}$//')" "$t" --include-ignored --test-threads=1 --nocapture
  done
fi

# 3. check every scene
shopt -s nullglob
scenes=("$scenes_dir"/*.toml "$scenes_dir"/glass/*.toml)
if [ ${#scenes[@]} -eq 0 ]; then
  skipped check "no scenes in $scenes_dir"
else
  for s in "${scenes[@]}"; do
    step "check-$(basename "$(dirname "$s")")-$(basename "$s" .toml)" "$strata" check --require-cuda $wgpu_flag "$s"
  done
fi

# 4. bench: 30 renders per layout of the paper's benchmark scene
paper="$scenes_dir/paper51.toml"
if [ -f "$paper" ]; then
  all_layouts=(--layout naive --layout incremental --layout hybrid)
  step bench-cuda "$strata" bench "$paper" --backend cuda "${all_layouts[@]}" --renders 30
  [ -n "$wgpu_flag" ] && step bench-wgpu "$strata" bench "$paper" --backend wgpu "${all_layouts[@]}" --renders 30
  # The paper's baseline: the sequential CPU reference, on this machine's CPU.
  step bench-cpu-recursive "$strata" bench "$paper" --algorithm recursive --renders 5
  step bench-cpu-layered "$strata" bench "$paper" --backend cpu --renders 5
else
  skipped bench "no $paper"
fi

# 4b. the debug mode (sync after every launch) and --backend auto on a GPU machine
if [ -f "$paper" ]; then
  STRATA_CUDA_SYNC=1 step sync-mode "$strata" render "$paper" --backend cuda --layout hybrid -o "$logs/sync-hybrid.png"
  if step auto "$strata" render "$paper" --backend auto -o "$logs/auto.png"; then
    grep -q " on cuda " "$logs/auto.log" \
      || { note "FAIL    auto-picks-cuda: --backend auto did not pick CUDA (see auto.log)"; status=1; }
  fi
fi

# 5. sanitizer: one render per layout under memcheck; racecheck for the shared layouts
if [ -z "$sanitizer" ]; then
  skipped sanitizer "compute-sanitizer not found"
elif [ ! -f "$paper" ]; then
  skipped sanitizer "no $paper"
else
  for layout in naive incremental hybrid bvh; do
    step "memcheck-$layout" "$sanitizer" --tool memcheck --error-exitcode 9 --leak-check full \
      "$strata" render "$paper" --backend cuda --layout "$layout" -o "$logs/memcheck-$layout.png"
  done
  # Forward accumulation and the megakernel (their own kernels: accumulate, mega).
  for p in split mega; do
    step "memcheck-forward-$p" "$sanitizer" --tool memcheck --error-exitcode 9 --leak-check full \
      "$strata" render "$paper" --backend cuda --accumulate forward --pipeline "$p" -o "$logs/memcheck-forward-$p.png"
  done
  for layout in incremental hybrid; do
    step "racecheck-$layout" "$sanitizer" --tool racecheck --error-exitcode 9 \
      "$strata" render "$paper" --backend cuda --layout "$layout" -o "$logs/racecheck-$layout.png"
  done
  # --compact on: the work lists' appends (a shared-memory scan per block) and the
  # listed kernels, on a scene where most rays die.
  sparse="$scenes_dir/sparse.toml"
  if [ -f "$sparse" ]; then
    for layout in naive hybrid bvh; do
      step "memcheck-compact-$layout" "$sanitizer" --tool memcheck --error-exitcode 9 --leak-check full \
        "$strata" render "$sparse" --backend cuda --layout "$layout" --compact on -o "$logs/memcheck-compact-$layout.png"
    done
    step "racecheck-compact" "$sanitizer" --tool racecheck --error-exitcode 9 \
      "$strata" render "$sparse" --backend cuda --layout hybrid --compact on -o "$logs/racecheck-compact.png"
  else
    skipped sanitizer-compact "no $sparse"
  fi
fi

echo "gpu-check: summary in $summary"
cat "$summary"
exit $status
