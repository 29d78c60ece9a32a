#!/usr/bin/env bash
# The bvh layout's two CUDA walks A/B on the GPU machine (docs/bvh.md "Traversal"): the
# test that the stackless walk's images equal the stack walk's, then SPD's sphereflake at
# sizes 2 and 6, at 1024x1024 (issue 12's size), benched with STRATA_CUDA_BVH_WALK=stack
# and =stackless from one binary (the JSON of each walk in its own file). Runs from a folder made by
# ci/package-gpu-check.sh:   bash DIR/gpu-bvh-walk.sh [LOGDIR]   (default /tmp/bvh-walk)
set -uo pipefail
cd "$(dirname "$0")"
S=./strata
out="${1:-/tmp/bvh-walk}"
mkdir -p "$out"
fail=0
echo "== $(date -u +%FT%TZ) $(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null)"
t=tests/cuda_bvh
if [ -x "$t" ]; then
  echo "\$ $t --include-ignored --test-threads=1 --nocapture"
  "$t" --include-ignored --test-threads=1 --nocapture || fail=1
else
  echo "gpu-bvh-walk: FAILED: no $t binary here" >&2; fail=1
fi
for n in 2 6; do
  f="$out/balls$n.toml"
  if [ ! -e "$f" ]; then
    $S scene balls --size $n -o "$f.512" || fail=1
    sed -e 's/^width = .*/width = 1024/' -e 's/^height = .*/height = 1024/' "$f.512" >"$f" && rm -f "$f.512"
  fi
  for w in stack stackless; do
    echo "\$ STRATA_CUDA_BVH_WALK=$w strata bench $f --backend cuda --layout bvh --renders 10"
    STRATA_CUDA_BVH_WALK=$w $S bench "$f" --backend cuda --layout bvh --renders 10 \
      --json "$out/balls$n-$w.json" || fail=1
  done
done
exit $fail
