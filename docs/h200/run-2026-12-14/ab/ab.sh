#!/usr/bin/env bash
# Before/after on the same card: strata.base (main 2008b25, before the shadow layouts, the
# stackless walk and the robust-only module) and strata, paper51 and matte, CUDA, every
# paper layout and pipeline, interleaved twice; then 2048x2048 with 8 bounces (wall
# against device) on CUDA and wgpu.
logs="$1"; mkdir -p "$logs"; cd "$(dirname "$0")"
f=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json; [ -f $f ] && export VK_DRIVER_FILES=$f
sel=(--backend cuda --layout naive --layout incremental --layout hybrid --pipeline split --pipeline fused --pipeline mega --rgb8 --renders 30 --reference-renders 1)
for round in 1 2; do
  for b in strata.base strata; do
    scenes="paper51"; [ $round = 1 ] && scenes="paper51 matte"
    for s in $scenes; do
      timeout 60 ./$b bench scenes/$s.toml "${sel[@]}" --json "$logs/$b-$s-$round.json" > "$logs/$b-$s-$round.txt" 2>&1
      echo "$b $s round $round rc=$? at $SECONDS s" >> "$logs/summary.txt"
    done
  done
done
for b in strata.base strata; do
  timeout 60 ./$b bench scenes/paper51.toml --backend cuda --backend wgpu --layout naive --pipeline split --pipeline fused --rgb8 --bounces 8 --sweep resolution --sweep-values 2048 --renders 10 --json "$logs/$b-2048-b8.json" > "$logs/$b-2048-b8.txt" 2>&1
  echo "$b 2048 b8 rc=$? at $SECONDS s" >> "$logs/summary.txt"
done
