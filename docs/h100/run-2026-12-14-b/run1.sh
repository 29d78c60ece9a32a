#!/usr/bin/env bash
# Device call 1: A/B of the fused-word experiment and of the bvh shadow test + per-frame
# cut memo (strata.old = main at 9f604b2), then the full benchmark (no sweeps) and ncu of the peer against strata's kernels.
set -u
[ -d /tmp/pkg ] || { cd /tmp && tar xJf "$OLDPWD/.gpu/pkg.txz"; }
cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d)
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/card.txt"
mkdir -p /tmp/logs
part() {  # part NAME SECONDS SCRIPT [ENV...]
  local name="$1" secs="$2" script="$3"; shift 3
  env "$@" timeout "$secs" bash "$script" "/tmp/logs/$name" > "/tmp/logs/$name.out" 2>&1
  echo "$name rc=$? at $SECONDS s" >> "$OUT/card.txt"
  rm -f /tmp/logs/$name/*.pfm /tmp/logs/$name/*.png /tmp/logs/$name/*.toml; rm -rf /tmp/logs/$name/work
  (cd /tmp/logs && tar czf "$OUT/$name.tgz" "$name" "$name.out")
}
cat > /tmp/ab.sh <<'AB'
cd /tmp/pkg; mkdir -p "$1"
ROUNDS=2 RENDERS=20 bash gpu-ab.sh ./strata ./strata.fw "$1" paper51 matte
python3 gpu-ab-table.py "$1" strata strata.fw > "$1/table.txt" 2>&1
AB
cat > /tmp/b6.sh <<'B6'
cd /tmp/pkg; mkdir -p "$1"
./strata scene balls --size 6 -o /tmp/b6.toml && sed -i -e 's/^width = .*/width = 1024/' -e 's/^height = .*/height = 1024/' /tmp/b6.toml
./strata scene balls --size 2 -o /tmp/b2.toml && sed -i -e 's/^width = .*/width = 1024/' -e 's/^height = .*/height = 1024/' /tmp/b2.toml
for r in 1 2; do for b in strata.old strata; do for s in b2 b6; do
  ./$b bench /tmp/$s.toml --backend cuda --backend wgpu --layout bvh --renders 5 --reference-max-work 1 --json "$1/$b-$s-$r.json" > "$1/$b-$s-$r.txt" 2>&1
  echo "$b $s $r rc=$? $SECONDS s" >> "$1/summary.txt"
done; done; done
B6
part ab 90 /tmp/ab.sh
part b6 75 /tmp/b6.sh
part bench 240 gpu-bench.sh SKIP_SWEEPS=1 OTHER_RENDERS=10 STEP_BUDGET_S=225
cat > /tmp/ncu.sh <<'NCU'
cd /tmp/pkg; mkdir -p "$1"
ncu=$(command -v ncu || ls /usr/local/cuda/bin/ncu)
peer=/tmp/logs/bench/peers/megakernel
./strata export scenes/paper51.toml -o /tmp/p51.txt
S="--section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats --section InstructionStats --section SchedulerStats --section ComputeWorkloadAnalysis --section MemoryWorkloadAnalysis"
timeout 30 $ncu $S -k render -c 1 $peer /tmp/p51.txt /tmp/p.pfm /tmp/p.json 1 0 > "$1/peer.txt" 2>&1
STRATA_CUDA_GRAPH=0 timeout 30 $ncu $S -k mega -c 1 ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline mega -o /tmp/m.png > "$1/mega.txt" 2>&1
STRATA_CUDA_GRAPH=0 timeout 30 $ncu $S -k regex:shadows_naive -c 1 ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline split -o /tmp/s.png > "$1/shadows.txt" 2>&1
STRATA_CUDA_GRAPH=0 timeout 30 $ncu $S -k regex:intersect_naive -c 1 ./strata render scenes/paper51.toml --backend cuda --layout naive --pipeline split -o /tmp/s.png > "$1/intersect.txt" 2>&1
NCU
part ncu 125 /tmp/ncu.sh
cat "$OUT/card.txt"; cat /tmp/logs/ab/table.txt; for n in b6 bench; do echo "== $n"; grep -hv "^PASS" /tmp/logs/$n/summary.txt 2>/dev/null | head -30; done
