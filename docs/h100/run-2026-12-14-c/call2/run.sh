#!/usr/bin/env bash
# Device call: A/B/C of the culled fused bounce: strata.base (main), strata.packets (culled
# always, 05f2551), strata.dense (plain scan where the cone culls little); paper51, matte.
set -u
[ -d /tmp/pkg ] && rm -rf /tmp/pkg
cd /tmp && tar xJf "$OLDPWD/.gpu/pkg.txz"
cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d)
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/card.txt"
mkdir -p /tmp/logs/abc; L=/tmp/logs/abc
nvcc=$(command -v nvcc || ls /usr/local/cuda/bin/nvcc)
$nvcc -O3 -arch=sm_90 -o /tmp/megakernel peers/cuda/megakernel.cu > "$L/nvcc.txt" 2>&1
sel=(--backend cuda --layout naive --pipeline fused --pipeline mega --compact off --compact on --rgb8 --renders 20 --reference-renders 1)
for r in 1 2; do for s in paper51 matte; do for b in strata.base strata.packets strata.dense; do
  peer=(); [ $b = strata.dense ] && peer=(--peer "cuda-megakernel=/tmp/megakernel")
  timeout 40 ./$b bench scenes/$s.toml "${sel[@]}" "${peer[@]}" --json "$L/$b-$s-$r.json" > "$L/$b-$s-$r.txt" 2>&1
  echo "$b $s $r rc=$? at $SECONDS s" >> "$L/summary.txt"
done; done; done
ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu); export STRATA_CUDA_GRAPH=0
for c in off on; do
  timeout 40 $ncu --section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats -k regex:bounce_fused -c 4 \
    ./strata.dense render scenes/paper51.toml --backend cuda --layout naive --pipeline fused --compact $c -o "$L/x.png" > "$L/ncu-dense-$c.txt" 2>&1
  echo "ncu dense $c rc=$?" >> "$L/summary.txt"
done
./tests/fused cuda --include-ignored --test-threads=1 > "$L/test-fused.txt" 2>&1; echo "test fused rc=$?" >> "$L/summary.txt"
rm -f $L/*.png; (cd /tmp/logs && tar czf "$OUT/abc.tgz" abc)
cat "$OUT/card.txt" "$L/summary.txt"; grep -h "test result" $L/test-fused.txt
