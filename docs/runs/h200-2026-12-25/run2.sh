#!/usr/bin/env bash
# GPU run: the tree on CUDA (checks, tests, bench, worst case), main against fbf59e1
# (identity, A/B), the viewer's fps, startup. Logs under $OUT/logs.
set -u
T0=$SECONDS
mkdir -p /tmp/w && tar xJf .gpu/pkg.tar.xz -C /tmp/w
P=/tmp/w/pkg
for f in .gl/*.deb; do dpkg -x $f /; done; ldconfig
export XDG_RUNTIME_DIR=$(mktemp -d)
L=$OUT/logs; mkdir -p $L/ab $L/img
cd $P
export STRATA_SCENES=$P/scenes
el() { echo "[$((SECONDS-T0)) s] $*" | tee -a $L/progress.txt; }
left() { echo $((560 - (SECONDS - T0))); }
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv > $L/device.txt 2>&1
./strata devices >> $L/device.txt 2>&1
./strata scene balls --size 6 -o /tmp/balls6.toml 2>>$L/progress.txt
el start
# 1. the tree on CUDA: check every glass scene (CUDA and wgpu, every layout, vs f64 and each other)
for s in glass bubble diamond field; do
  timeout 60 ./strata check --require-cuda --require-wgpu scenes/glass/$s.toml > $L/check-glass-$s.txt 2>&1; echo "check $s rc=$?" >> $L/progress.txt
done
timeout 120 tests/tree --include-ignored --test-threads=1 > $L/test-tree.txt 2>&1; echo "tree tests rc=$? $(grep 'test result' $L/test-tree.txt)" >> $L/progress.txt
# repeated CUDA renders bit-identical, pictures
for s in glass bubble diamond field; do
  ./strata render scenes/glass/$s.toml --backend cuda -o /tmp/a.pfm 2>$L/render-glass-$s.txt; ./strata render scenes/glass/$s.toml --backend cuda -o /tmp/b.pfm 2>>$L/render-glass-$s.txt
  cmp -s /tmp/a.pfm /tmp/b.pfm && echo "REPEAT-IDENTICAL cuda $s" >> $L/progress.txt || echo "REPEAT-DIFFER cuda $s" >> $L/progress.txt
  ./strata render scenes/glass/$s.toml --backend cuda -o $L/img/$s.png 2>/dev/null
done
el "tree checks done"
# 2. identity main vs base
id() { local n=$1 s=$2; shift 2
  ./strata.base render $s "$@" -o /tmp/b-$n.pfm >/tmp/b.log 2>&1; rb=$?
  ./strata render $s "$@" -o /tmp/n-$n.pfm >/tmp/n.log 2>&1; rn=$?
  ./strata.base render $s "$@" -o /tmp/b-$n.png >/dev/null 2>&1; ./strata render $s "$@" -o /tmp/n-$n.png >/dev/null 2>&1
  if [ $rb = 0 ] && [ $rn = 0 ] && cmp -s /tmp/b-$n.pfm /tmp/n-$n.pfm && cmp -s /tmp/b-$n.png /tmp/n-$n.png; then echo "IDENTICAL $n: $*"; else echo "DIFFER $n (rc $rb/$rn): $*"; tail -1 /tmp/b.log /tmp/n.log; fi; }
{ PS=scenes/paper51.toml
for lay in naive incremental hybrid bvh; do id cuda-$lay $PS --backend cuda --layout $lay --pipeline split; id wgpu-$lay $PS --backend wgpu --layout $lay --pipeline split; done
for pl in fused mega; do id cuda-$pl $PS --backend cuda --layout naive --pipeline $pl; id wgpu-$pl $PS --backend wgpu --layout naive --pipeline $pl; done
id cuda-default $PS --backend cuda; id wgpu-default $PS --backend wgpu
id cuda-compact scenes/sparse.toml --backend cuda --compact on; id wgpu-compact scenes/sparse.toml --backend wgpu --compact on
id cuda-forward $PS --backend cuda --accumulate forward; id cuda-f64 $PS --backend cuda --precision f64
id cuda-mirrors scenes/mirrors.toml --backend cuda
id cuda-balls6 /tmp/balls6.toml --backend cuda --layout bvh; id wgpu-balls6 /tmp/balls6.toml --backend wgpu --layout bvh
STRATA_CUDA_GRAPH=0 id cuda-nograph $PS --backend cuda
STRATA_CUDA_BVH_WALK=stackless id cuda-stackless $PS --backend cuda --layout bvh
} > $L/identity.txt 2>&1
el "identity: $(grep -c IDENTICAL $L/identity.txt) identical, $(grep -c DIFFER $L/identity.txt) differ"
# 3. A/B paper51 and balls6
ROUNDS=2 RENDERS=30 timeout 150 bash gpu-ab.sh ./strata.base ./strata $L/ab paper51 > $L/ab.txt 2>&1
for r in 1 2; do for b in strata.base strata; do
  timeout 40 ./$b bench /tmp/balls6.toml --backend cuda --layout bvh --renders 20 --reference-renders 1 --json $L/ab/$b-balls6-$r.json > $L/ab/$b-balls6-$r.txt 2>&1
done; done
python3 gpu-ab-table.py $L/ab strata.base strata > $L/ab-table.txt 2>&1
el "ab done"
# 4. tree bench: device and wall, error vs f64, cut-off error against time
timeout 90 ./strata bench scenes/glass/glass.toml scenes/glass/bubble.toml scenes/glass/diamond.toml scenes/glass/field.toml --backend cuda --backend wgpu --layout naive --layout bvh --renders 10 --json $L/bench-glass.json > $L/bench-glass.txt 2>&1; echo "bench glass rc=$?" >> $L/progress.txt
timeout 60 ./strata bench scenes/glass/field.toml --backend cuda --layout naive --tolerance 0,0.0005,0.002,0.01,0.05 --renders 10 --json $L/bench-glass-cutoff.json > $L/bench-glass-cutoff.txt 2>&1; echo "bench cutoff rc=$?" >> $L/progress.txt
el "tree bench done"
# 5. worst case: the all-glass pair at depth 16 (tolerance 0), growing sizes, cuda and wgpu
sed -e 's/transmission = 0.95/transmission = 1.0/' -e 's/max_bounces = 8/max_bounces = 15/' scenes/glass/bubble.toml > /tmp/deep.toml
for be in cuda wgpu; do for sz in 256 1024 2048; do
  sed -e "s/width = 240/width = $sz/" -e "s/height = 240/height = $sz/" /tmp/deep.toml > /tmp/deep$sz.toml
  timeout 40 /usr/bin/time -f "wall %e s, max rss %M KB" ./strata render /tmp/deep$sz.toml --backend $be --tolerance 0 -o /tmp/deep.png > $L/deep-$be-$sz.txt 2>&1; echo "deep $be $sz rc=$?" >> $L/progress.txt
done; done
el "deep done"
# 6. viewer fps
timeout 100 bash view-fps.sh cuda,wgpu 60 > $L/view-fps.md 2>&1
el "viewfps done"
# 7. startup
{ for i in 1 2 3; do /usr/bin/time -f "render cuda wall %e s" ./strata render scenes/paper51.toml --backend cuda -o /tmp/s.png; done
  CUDA_CACHE_DISABLE=1 /usr/bin/time -f "render cuda nocache wall %e s" ./strata render scenes/paper51.toml --backend cuda -o /tmp/s.png
  for i in 1 2; do /usr/bin/time -f "render wgpu wall %e s" ./strata render scenes/paper51.toml --backend wgpu -o /tmp/s.png; done
  /usr/bin/time -f "devices wall %e s" ./strata devices
} > $L/startup.txt 2>&1
el "startup done"
# 8. sanitizer on a glass render
timeout 60 compute-sanitizer --tool memcheck --error-exitcode 9 ./strata render scenes/glass/field.toml --backend cuda -o /tmp/m.png > $L/memcheck-glass.txt 2>&1; echo "memcheck glass rc=$?" >> $L/progress.txt
# 9. GPU tests, as time allows
for t in tests/multi_device tests/cuda tests/sessions tests/encode tests/fused tests/layouts tests/compact tests/precision tests/forward tests/cuda_bvh; do
  [ -x $t ] || continue; l=$(left); [ $l -lt 15 ] && { echo "SKIPPED $(basename $t): out of time" >> $L/tests-summary.txt; continue; }
  timeout $l $t --include-ignored --test-threads=1 > $L/test-$(basename $t).log 2>&1; echo "$(basename $t) rc=$? $(grep -E '^test result' $L/test-$(basename $t).log | tail -1)" >> $L/tests-summary.txt
done
el done
