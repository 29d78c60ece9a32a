#!/usr/bin/env bash
# Builds the release binary and test binaries and puts what ci/gpu-check.sh needs into
# one folder, for a GPU machine without cargo:  ci/package-gpu-check.sh DIR
#   DIR/strata  DIR/tests/<test binaries>  DIR/scenes/*.toml  DIR/gpu-check.sh
#   DIR/gpu-bench.sh  DIR/gpu-jobs.sh  DIR/gpu-deep.sh  DIR/strata_kernels*.ptx (for ptxas)
#   DIR/peers/ (bench/peers: CUDA C++ sources, the PyTorch peer)
#   DIR/fonts/ (a TrueType font for the report's plots, where this machine has one)
# then, there:  bash DIR/gpu-check.sh LOGDIR;  bash DIR/gpu-bench.sh LOGDIR;
#   bash DIR/gpu-jobs.sh LOGDIR (tiles, frames, devices and the cost of splitting);
#   bash DIR/gpu-deep.sh LOGDIR; bash DIR/gpu-bvh-walk.sh LOGDIR (the bvh walks A/B);
#   bash DIR/gpu-ab.sh BASE NEW LOGDIR [SCENE...] (two binaries before/after, interleaved)
#   bash DIR/view-fps.sh [cuda,wgpu] [FRAMES] (strata view's headless frame rates, a table)
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 DIR" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$1"
cd "$root"
cargo build --release --quiet
# The test binaries the build just made, as cargo names them (JSON: one per target).
bins="$(cargo test --release --no-run --message-format=json --quiet -p strata-tests 2>/dev/null \
  | grep -o '"executable":"[^"]*"' | cut -d'"' -f4)"
rm -rf "$out"
mkdir -p "$out/tests"
cp target/release/strata "$out/"
for b in $bins; do cp "$b" "$out/tests/$(basename "$b" | sed 's/-[0-9a-f]\{16\}$//')"; done
# Symbols off: the package must travel to the GPU machine in one carry.
command -v strip >/dev/null && strip "$out/strata" "$out"/tests/*
cp -r scenes "$out/" 2>/dev/null || mkdir -p "$out/scenes"
cp ci/view-fps.sh ci/gpu-steps.sh ci/gpu-check.sh ci/gpu-extra.sh ci/gpu-bench.sh ci/gpu-bvh.sh ci/gpu-bvh-walk.sh ci/gpu-jobs.sh ci/gpu-deep.sh ci/gpu-ab.sh ci/gpu-ab-table.py "$out/"
cp kernels-ptx/ptx/strata_kernels.ptx kernels-ptx/ptx/strata_kernels_any_test.ptx "$out/"
cp -r bench/peers "$out/peers"
for f in /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf /usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf; do
  [ -f "$f" ] && { mkdir -p "$out/fonts"; cp "$f" "$out/fonts/"; break; }
done
mkdir -p "$out/extra" && cp scenes/extra/*.toml "$out/extra/"
# The Vulkan loader packages for wgpu, where they were fetched (see gpu-check.sh).
[ -d .gl ] && cp -r .gl "$out/"
echo "package-gpu-check: $out: strata, $(ls "$out/tests" | wc -l) test binaries, $(ls "$out/scenes" | wc -l) scenes"
