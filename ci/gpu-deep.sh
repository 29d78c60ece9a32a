#!/usr/bin/env bash
# Deep bounces in constant memory, and each kernel's registers, on the GPU machine, from
# the folder ci/package-gpu-check.sh makes (or a checkout after `cargo build --release`):
#
#   bash gpu-deep.sh LOGDIR
#
# Steps, each logged to LOGDIR/<step>.log and summed up in LOGDIR/summary.txt:
#   1. ptxas: `ptxas -arch=$ARCH -v` of the two shipped modules: registers, spills and
#      stack of every kernel (camera, intersect_*, shadows_*, lighting, bounce_fused, mega,
#      ...), tabled in LOGDIR/registers.txt (strata_kernels.ptx, the robust f32 sphere
#      test of every default render) and LOGDIR/registers_any_test.txt
#      (strata_kernels_any_test.ptx: --intersect textbook, --precision f64). The driver
#      JIT-compiles the same PTX at run time; ptxas of the installed CUDA gives its
#      allocation.
#   2. check-deep-256: `strata check --accumulate forward` of extra/deep_256_b1000.toml
#      (a closed mirror room, 1000 bounces, every ray traced to the end) on CUDA and wgpu
#      against the f64 reference: forward, stack and mega rows.
#   3. deep-4096-*: extra/deep_4096_b1000.toml (4096x4096, 1000 bounces; its stack would
#      be 1001 layers x 256 MiB) rendered with --accumulate forward on CUDA (split, fused,
#      mega) and wgpu (split, fused, mega), every bounce traced (--tolerance 0): wall time, the session's bytes (strata's stderr) and the
#      peak of nvidia-smi's memory.used sampled every 100 ms, in LOGDIR/deep.txt; the
#      images compared with each other (LOGDIR/deep-*.pfm are removed after).
#   4. deep-auto: --accumulate auto on CUDA must choose forward for it.
# Options by environment: ARCH (sm_90), NO_WGPU=1. Exit status 1 when any step failed.
set -uo pipefail

[ $# -ge 1 ] || { echo "usage: $0 LOGDIR" >&2; exit 2; }
logs="$1"
mkdir -p "$logs"
logs="$(cd "$logs" && pwd)"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ -x "$here/strata" ]; then
  root="$here"; strata="${STRATA_BIN:-$here/strata}"; extra="$here/extra"; ptx="$here"
else
  root="$(cd "$here/.." && pwd)"; strata="${STRATA_BIN:-$root/target/release/strata}"
  extra="$root/scenes/extra"; ptx="$root/kernels-ptx/ptx"
fi
arch="${ARCH:-sm_90}"
. "$here/gpu-steps.sh"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
wgpu_flag=--require-wgpu
if [ "${NO_WGPU:-0}" = 1 ]; then wgpu_flag=""; else vulkan_loader; fi

# 1. registers per kernel
ptxas="$(command -v ptxas || ls /usr/local/cuda/bin/ptxas 2>/dev/null || true)"
if [ -z "$ptxas" ]; then
  skipped ptxas "no ptxas (CUDA toolkit) on this machine"
else
  for module in strata_kernels strata_kernels_any_test; do
    table="$logs/registers${module#strata_kernels}.txt"
    step "ptxas-$module" "$ptxas" -arch="$arch" -v "$ptx/$module.ptx" -o /dev/null || continue
    awk '/Compiling entry function/ { k = $0; sub(/.*function .?/, "", k); sub(/.? for .*/, "", k) }
         /bytes stack frame/ && k != "" { frame = $1; spill = $5 }
         /Used [0-9]+ registers/ && k != "" { r = $0; sub(/.*Used /, "", r); sub(/ registers.*/, "", r);
           printf "%-32s %4s registers  %s bytes stack  %s bytes spill stores\n", k, r, frame, spill; k = "" }' \
      "$logs/ptxas-$module.log" | sort >"$table"
    { echo "== $module"; cat "$table"; } >>"$summary"
  done
fi

# 2. 1000 bounces against the f64 reference, at a size it can afford
step check-deep-256 "$strata" check --require-cuda $wgpu_flag --accumulate forward "$extra/deep_256_b1000.toml"

# 3. 4096x4096, 1000 bounces, forward: time and device memory
deep="$extra/deep_4096_b1000.toml"
peak_during() {  # peak_during NAME CMD...: step NAME, with the peak memory.used noted
  local name="$1"; shift
  nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits -lms 100 >"$logs/$name.mem" 2>/dev/null &
  local smi=$!
  step "$name" "$@"
  local rc=$?
  kill "$smi" 2>/dev/null; wait "$smi" 2>/dev/null
  local peak; peak="$(sort -n "$logs/$name.mem" | tail -1)"
  {
    echo "$name: $(grep -h ' ms -> ' "$logs/$name.log" | sed 's/.*: \([0-9.]* ms\) -> .*/\1 wall/')," \
         "peak device memory.used ${peak:-?} MiB (before: $(head -1 "$logs/$name.mem" 2>/dev/null || echo ?) MiB);" \
         "$(grep -h 'session memory' "$logs/$name.log" | sed 's/^strata: //')"
  } | tee -a "$logs/deep.txt" >>"$summary"
  return $rc
}
for p in split fused mega; do
  peak_during "deep-4096-cuda-$p" "$strata" render "$deep" --backend cuda --accumulate forward --tolerance 0 --pipeline "$p" \
    -o "$logs/deep-cuda-$p.png" --float-out "$logs/deep-cuda-$p.pfm"
done
if [ -n "$wgpu_flag" ]; then
  for p in split fused mega; do
    peak_during "deep-4096-wgpu-$p" "$strata" render "$deep" --backend wgpu --accumulate forward --tolerance 0 --pipeline "$p" \
      -o "$logs/deep-wgpu-$p.png" --float-out "$logs/deep-wgpu-$p.pfm"
  done
fi
for other in cuda-fused cuda-mega wgpu-split wgpu-fused wgpu-mega; do
  [ -f "$logs/deep-$other.pfm" ] && [ -f "$logs/deep-cuda-split.pfm" ] \
    && step "compare-deep-$other" "$strata" compare --min-within 0.999 "$logs/deep-$other.pfm" "$logs/deep-cuda-split.pfm"
done
rm -f "$logs"/deep-*.pfm

# 4. auto chooses forward where the stack cannot fit whole
if step deep-auto "$strata" render "$deep" --backend cuda --accumulate auto --tolerance 0 -o "$logs/deep-auto.png"; then
  grep -q -- "--accumulate auto: forward" "$logs/deep-auto.log" \
    || { note "FAIL    deep-auto-forward: --accumulate auto did not choose forward (see deep-auto.log)"; status=1; }
fi

note "gpu-deep: $( [ $status -eq 0 ] && echo all passed || echo some steps failed ) (logs in $logs)"
exit $status
