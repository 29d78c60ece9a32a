#!/usr/bin/env bash
# GPU run 3: what run 2's logs lost (too many files came back: everything is one archive
# now), with the tree's capacity fix: the tree's CUDA tests and checks, the worst case,
# the viewer's fps, startup, memcheck, the GPU tests; identity of main against fbf59e1.
set -u
T0=$SECONDS
mkdir -p /tmp/w && tar xJf .gpu/pkg.tar.xz -C /tmp/w
P=/tmp/w/pkg
for f in .gl/*.deb; do dpkg -x $f /; done; ldconfig
export XDG_RUNTIME_DIR=$(mktemp -d)
L=/tmp/logs; mkdir -p $L/img
trap 'tar czf $OUT/logs.tgz -C /tmp logs' EXIT
cd $P
export STRATA_SCENES=$P/scenes
el() { echo "[$((SECONDS-T0)) s] $*" | tee -a $L/progress.txt; }
left() { echo $((500 - (SECONDS - T0))); }
{ nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv; ./strata devices; } > $L/device.txt 2>&1
el start
timeout 150 tests/tree --include-ignored --test-threads=1 > $L/test-tree.txt 2>&1; echo "tree tests rc=$? $(grep 'test result' $L/test-tree.txt)" >> $L/progress.txt
for s in glass field; do
  timeout 40 ./strata check --require-cuda --require-wgpu scenes/glass/$s.toml > $L/check-glass-$s.txt 2>&1; echo "check $s rc=$?" >> $L/progress.txt
done
for s in glass bubble diamond field; do
  ./strata render scenes/glass/$s.toml --backend cuda -o /tmp/a.pfm 2>$L/render-glass-$s.txt; ./strata render scenes/glass/$s.toml --backend cuda -o /tmp/b.pfm 2>>$L/render-glass-$s.txt
  cmp -s /tmp/a.pfm /tmp/b.pfm && echo "REPEAT-IDENTICAL cuda $s" >> $L/progress.txt || echo "REPEAT-DIFFER cuda $s" >> $L/progress.txt
done
el "tree checks done"
timeout 60 ./strata bench scenes/glass/glass.toml scenes/glass/bubble.toml scenes/glass/diamond.toml scenes/glass/field.toml --backend cuda --backend wgpu --layout naive --layout bvh --renders 10 --json $L/bench-glass.json > $L/bench-glass.txt 2>&1; echo "bench glass rc=$?" >> $L/progress.txt
sed -e 's/transmission = 0.95/transmission = 1.0/' -e 's/max_bounces = 8/max_bounces = 15/' scenes/glass/bubble.toml > /tmp/deep.toml
for be in cuda wgpu; do for sz in 512 1024 2048 4096; do
  sed -e "s/width = 240/width = $sz/" -e "s/height = 240/height = $sz/" /tmp/deep.toml > /tmp/deep$sz.toml
  timeout 30 /usr/bin/time -f "wall %e s, max rss %M KB" ./strata render /tmp/deep$sz.toml --backend $be --tolerance 0 -o /tmp/deep.png > $L/deep-$be-$sz.txt 2>&1; echo "deep $be $sz tol0 rc=$?" >> $L/progress.txt
  timeout 30 /usr/bin/time -f "wall %e s, max rss %M KB" ./strata render /tmp/deep$sz.toml --backend $be -o /tmp/deep.png > $L/deep-$be-$sz-default.txt 2>&1; echo "deep $be $sz default rc=$?" >> $L/progress.txt
done; done
el "deep done"
timeout 90 bash view-fps.sh cuda,wgpu 60 > $L/view-fps.md 2>&1
el "viewfps done"
{ for i in 1 2 3; do /usr/bin/time -f "render cuda wall %e s" ./strata render scenes/paper51.toml --backend cuda -o /tmp/s.png; done
  CUDA_CACHE_DISABLE=1 /usr/bin/time -f "render cuda nocache wall %e s" ./strata render scenes/paper51.toml --backend cuda -o /tmp/s.png
  for i in 1 2; do /usr/bin/time -f "render wgpu wall %e s" ./strata render scenes/paper51.toml --backend wgpu -o /tmp/s.png; done
  /usr/bin/time -f "devices wall %e s" ./strata devices
  ./strata render scenes/paper51.toml --backend cuda --timings -o /tmp/s.png
} > $L/startup.txt 2>&1
el "startup done"
timeout 60 compute-sanitizer --tool memcheck --error-exitcode 9 ./strata render scenes/glass/field.toml --backend cuda -o /tmp/m.png > $L/memcheck-glass.txt 2>&1; echo "memcheck glass rc=$?" >> $L/progress.txt
timeout 40 compute-sanitizer --tool racecheck --error-exitcode 9 ./strata render scenes/glass/field.toml --backend cuda --layout hybrid -o /tmp/m.png > $L/racecheck-glass.txt 2>&1; echo "racecheck glass rc=$?" >> $L/progress.txt
for t in tests/multi_device tests/sessions tests/cuda tests/encode tests/fused tests/layouts tests/precision tests/compact tests/forward tests/cuda_bvh tests/intersect; do
  [ -x $t ] || continue; l=$(left); [ $l -lt 15 ] && { echo "SKIPPED $(basename $t): out of time" >> $L/tests-summary.txt; continue; }
  timeout $l $t --include-ignored --test-threads=1 > $L/test-$(basename $t).log 2>&1; echo "$(basename $t) rc=$? $(grep -E '^test result' $L/test-$(basename $t).log | tail -1)" >> $L/tests-summary.txt
done
el done
cat $L/progress.txt $L/tests-summary.txt
