#!/usr/bin/env bash
# run22 in priority order for little device time (L: the call's limit in seconds): the CUDA
# fused test (every scene, compaction off and on, against split bit for bit), the A/B of
# the spread bounce (base d3ba119 against new and the caps 4/16), `strata check` of every
# scene, the other tests, a second A/B round, the 8-bit wall of 04de6bb against d3ba119,
# ncu per-bounce times, synccheck, then the paper's benchmark with what is left.
set -u
L=${L:-300}
cd /tmp && rm -rf pkg && tar xJf "$OLDPWD/.gpu/pkg.txz" && cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d)
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv,noheader > "$OUT/card.txt"
ok() { [ $SECONDS -lt $((L - $1)) ]; }
C="$OUT/check"; A="$OUT/ab"; mkdir -p "$C" "$A"
logs="$C"; here=/tmp/pkg; root=/tmp/pkg; strata=/tmp/pkg/strata; . ./gpu-steps.sh; vulkan_loader
export STRATA_SCENES=/tmp/pkg/scenes
S=scenes/paper51.toml
cp ./strata ab/strata.new
test_one() {
  ok 70 && timeout 60 ./tests/$1 cuda --include-ignored --test-threads=1 > "$C/test-$1.log" 2>&1
  echo "test $1 rc=$? $(grep -h 'test result' $C/test-$1.log 2>/dev/null | tr '\n' ' ') $SECONDS s" >> "$OUT/card.txt"
}
ab() {
  ok 30 && timeout 25 ab/strata.$1 bench $S --backend cuda --layout naive --pipeline fused --compact on --rgb8 --renders 30 --reference-renders 1 > "$A/$1-$2.txt" 2>&1
  echo "ab $1 $2 rc=$? $SECONDS s" >> "$OUT/card.txt"
}
test_one fused
for b in base new g4 g16; do ab $b 1; done
for s in scenes/*.toml; do
  n=$(basename $s .toml)
  ok 45 && timeout 40 ./strata check --require-cuda --require-wgpu $s > "$C/check-$n.log" 2>&1
  echo "check $n rc=$? $SECONDS s" >> "$OUT/card.txt"
done
test_one quantize; test_one sessions
for b in base new; do ab $b 2; done
for b in main base; do
  ok 30 && timeout 25 ab/strata.$b bench $S --backend cuda --backend wgpu --layout naive --pipeline fused --rgb8 --renders 30 --reference-renders 1 > "$A/wall-$b.txt" 2>&1
  echo "wall $b rc=$? $SECONDS s" >> "$OUT/card.txt"
done
ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu)
for b in base new; do
  ok 45 && STRATA_CUDA_GRAPH=0 timeout 40 $ncu --metrics gpu__time_duration.sum,launch__registers_per_thread,sm__warps_active.avg.pct_of_peak_sustained_active -k regex:bounce_fused ab/strata.$b render $S --backend cuda --layout naive --pipeline fused --compact on -o /tmp/ncu-$b.png > "$A/ncu-$b.txt" 2>&1
  echo "ncu $b rc=$? $SECONDS s" >> "$OUT/card.txt"
done
san=$(command -v compute-sanitizer || ls /usr/local/cuda/bin/compute-sanitizer)
ok 40 && timeout 35 $san --tool synccheck --error-exitcode 9 ./strata render $S --backend cuda --pipeline fused --compact on -o /tmp/san.png > "$A/synccheck-fused-on.txt" 2>&1
echo "synccheck fused compact on rc=$? $SECONDS s" >> "$OUT/card.txt"
ok 120 && SKIP_SWEEPS=1 OTHER_RENDERS=10 STEP_BUDGET_S=$((L - SECONDS - 25)) timeout $((L - SECONDS - 5)) bash gpu-bench.sh "$OUT/bench" > "$OUT/bench.out" 2>&1
echo "gpu-bench rc=$? $SECONDS s" >> "$OUT/card.txt"
rm -rf "$OUT/bench/report/plots" 2>/dev/null
cat "$OUT/card.txt"
