#!/usr/bin/env bash
# Device call: the warp-culled fused bounce (packet.rs). Tests, sanitizer, A/B against
# main (strata.base), check of every scene, ncu of the fused bounces.
set -u
[ -d /tmp/pkg ] && rm -rf /tmp/pkg
cd /tmp && tar xJf "$OLDPWD/.gpu/pkg.txz"
cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d)
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/card.txt"
rm -rf /tmp/logs; mkdir -p /tmp/logs
part() {  # part NAME SECONDS SCRIPT
  local name="$1" secs="$2" script="$3"; shift 3
  mkdir -p /tmp/logs/$name
  timeout "$secs" bash "$script" "/tmp/logs/$name" > "/tmp/logs/$name.out" 2>&1
  echo "$name rc=$? at $SECONDS s" >> "$OUT/card.txt"
  rm -f /tmp/logs/$name/*.pfm /tmp/logs/$name/*.png
  (cd /tmp/logs && tar czf "$OUT/$name.tgz" "$name" "$name.out")
}
cat > /tmp/tests.sh <<'T'
cd /tmp/pkg
export STRATA_SCENES=/tmp/pkg/scenes
for t in fused compact forward; do
  ./tests/$t cuda --include-ignored --test-threads=1 > "$1/$t.txt" 2>&1; echo "$t rc=$?" >> "$1/summary.txt"
done
T
cat > /tmp/san.sh <<'T'
cd /tmp/pkg; san=$(command -v compute-sanitizer || ls /usr/local/cuda/bin/compute-sanitizer)
for c in off on; do for tool in synccheck memcheck; do
  $san --tool $tool --error-exitcode 9 ./strata render scenes/paper51.toml --backend cuda --pipeline fused --compact $c -o "$1/$tool-$c.png" > "$1/$tool-$c.txt" 2>&1
  echo "$tool compact=$c rc=$?" >> "$1/summary.txt"
done; done
$san --tool synccheck --error-exitcode 9 ./strata render scenes/sparse.toml --backend cuda --pipeline fused --compact on -o "$1/s.png" > "$1/synccheck-sparse.txt" 2>&1
echo "synccheck sparse rc=$?" >> "$1/summary.txt"
T
cat > /tmp/ab.sh <<'T'
cd /tmp/pkg
logs="$1"; here=/tmp/pkg; root=/tmp/pkg; strata=/tmp/pkg/strata; . ./gpu-steps.sh; vulkan_loader
nvcc=$(command -v nvcc || ls /usr/local/cuda/bin/nvcc)
$nvcc -O3 -arch=sm_90 -o /tmp/megakernel peers/cuda/megakernel.cu > "$1/nvcc.txt" 2>&1
sel=(--backend cuda --backend wgpu --layout naive --pipeline split --pipeline fused --pipeline mega --compact off --compact on --rgb8 --renders 20 --reference-renders 1)
for r in 1 2; do for s in paper51 matte; do for b in strata.base strata; do
  peer=(); [ $b = strata ] && peer=(--peer "cuda-megakernel=/tmp/megakernel")
  ./$b bench scenes/$s.toml "${sel[@]}" "${peer[@]}" --json "$1/$b-$s-$r.json" > "$1/$b-$s-$r.txt" 2>&1
  echo "$b $s $r rc=$? at $SECONDS s" >> "$1/summary.txt"
done; done; done
T
cat > /tmp/check.sh <<'T'
cd /tmp/pkg
for s in scenes/*.toml; do
  ./strata check --require-cuda "$s" > "$1/$(basename $s .toml).txt" 2>&1; echo "$s rc=$?" >> "$1/summary.txt"
  ./strata check --require-cuda --compact on "$s" > "$1/$(basename $s .toml)-compact.txt" 2>&1; echo "$s compact rc=$?" >> "$1/summary.txt"
done
T
cat > /tmp/ncu.sh <<'T'
cd /tmp/pkg; ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu); export STRATA_CUDA_GRAPH=0
for b in strata.base strata; do for c in off on; do
  timeout 40 $ncu --section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats -k regex:bounce_fused -c 4 \
    ./$b render scenes/paper51.toml --backend cuda --layout naive --pipeline fused --compact $c -o "$1/x.png" > "$1/ncu-$b-$c.txt" 2>&1
  echo "ncu $b $c rc=$?" >> "$1/summary.txt"
done; done
T
part tests 120 /tmp/tests.sh
part san 70 /tmp/san.sh
part ab 200 /tmp/ab.sh
part check 80 /tmp/check.sh
part ncu 70 /tmp/ncu.sh
cat "$OUT/card.txt"; for n in tests san ab check ncu; do echo "== $n"; grep -hv "rc=0" /tmp/logs/$n/summary.txt 2>/dev/null | head -20; done
grep -h "test result\|FAILED\|panicked" /tmp/logs/tests/*.txt | head -20
