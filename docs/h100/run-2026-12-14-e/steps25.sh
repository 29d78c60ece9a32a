#!/usr/bin/env bash
# The steps of run25.sh (which sets L, R and packs the results).
set -u
cd /tmp && rm -rf pkg && tar xJf "$OLDPWD/.gpu/pkg.txz" && cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d) STRATA_SCENES=/tmp/pkg/scenes
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv,noheader > $R/card.txt
ok() { [ $SECONDS -lt $((L - $1)) ]; }
log() { echo "$1 rc=$2 $SECONDS s" >> $R/card.txt; }
logs=$R/check; here=/tmp/pkg; root=/tmp/pkg; strata=/tmp/pkg/strata; . ./gpu-steps.sh; vulkan_loader
S=scenes/paper51.toml
ab() {
  ok 40 && timeout 25 ab/strata.$1 bench $S --backend cuda --layout naive --pipeline fused --compact on --rgb8 --renders 30 --reference-renders 1 > $R/ab/$1-$2.txt 2>&1
  log "ab $1 $2" $?
}
cp ./strata ab/strata.head
if [ "${PHASE:-all}" != bench ]; then
for t in tests/fused ab/fused.f74bb67; do
  ok 80 && timeout 70 ./$t cuda --include-ignored --test-threads=1 > $R/check/$(basename $t).log 2>&1
  rc=$?; log "test $t $(grep -h 'test result' $R/check/$(basename $t).log | tr '\n' ' ')" $rc
done
for b in d3ba119 head f74bb67 ae6230b; do ab $b 1; done
for s in scenes/*.toml; do
  n=$(basename $s .toml)
  ok 50 && timeout 40 ./strata check --require-cuda --require-wgpu $s > $R/check/check-$n.log 2>&1
  log "check $n" $?
done
for t in quantize sessions; do
  ok 70 && timeout 60 ./tests/$t cuda --include-ignored --test-threads=1 > $R/check/$t.log 2>&1
  rc=$?; log "test $t $(grep -h 'test result' $R/check/$t.log | tr '\n' ' ')" $rc
done
for b in d3ba119 head f74bb67; do ab $b 2; done
for b in 04de6bb d3ba119; do
  ok 40 && timeout 25 ab/strata.$b bench $S --backend cuda --backend wgpu --layout naive --pipeline fused --rgb8 --renders 30 --reference-renders 1 > $R/ab/wall-$b.txt 2>&1
  log "wall $b" $?
done
ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu)
san=$(command -v compute-sanitizer || ls /usr/local/cuda/bin/compute-sanitizer)
for b in head f74bb67; do
  ok 50 && STRATA_CUDA_GRAPH=0 timeout 40 $ncu --metrics gpu__time_duration.sum,launch__registers_per_thread -k regex:bounce_fused ab/strata.$b render $S --backend cuda --layout naive --pipeline fused --compact on -o /tmp/ncu.png > $R/ab/ncu-$b.txt 2>&1
  log "ncu $b" $?
  ok 45 && timeout 35 $san --tool synccheck --error-exitcode 9 ab/strata.$b render $S --backend cuda --pipeline fused --compact on -o /tmp/san.png > $R/ab/synccheck-$b.txt 2>&1
  log "synccheck $b" $?
done
fi
ok 130 && SKIP_SWEEPS=1 OTHER_RENDERS=10 STEP_BUDGET_S=$((L - SECONDS - 40)) timeout $((L - SECONDS - 30)) bash gpu-bench.sh $R/bench > $R/bench.out 2>&1
log gpu-bench $?
rm -rf $R/bench/report/plots
