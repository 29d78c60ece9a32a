#!/usr/bin/env bash
# Device call 2: the GPU check of main, the bvh A/B (strata.old = main at 9f604b2), the
# final binary's paper51/matte rows with the peer, the sphereflake checks 4-6 (512x512).
set -u
[ -d /tmp/pkg ] && rm -rf /tmp/pkg
cd /tmp && tar xJf "$OLDPWD/.gpu/pkg.txz"
cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d)
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/card.txt"
rm -rf /tmp/logs; mkdir -p /tmp/logs
part() {  # part NAME SECONDS SCRIPT [ENV...]
  local name="$1" secs="$2" script="$3"; shift 3
  env "$@" timeout "$secs" bash "$script" "/tmp/logs/$name" > "/tmp/logs/$name.out" 2>&1
  echo "$name rc=$? at $SECONDS s" >> "$OUT/card.txt"
  rm -f /tmp/logs/$name/*.pfm /tmp/logs/$name/*.png /tmp/logs/$name/*.toml; rm -rf /tmp/logs/$name/work
  (cd /tmp/logs && tar czf "$OUT/$name.tgz" "$name" "$name.out")
}
cat > /tmp/b6.sh <<'B6'
cd /tmp/pkg; mkdir -p "$1"
logs="$1"; here=/tmp/pkg; root=/tmp/pkg; strata=/tmp/pkg/strata; . ./gpu-steps.sh; vulkan_loader
./strata scene balls --size 6 -o /tmp/b6.toml && sed -i -e 's/^width = .*/width = 1024/' -e 's/^height = .*/height = 1024/' /tmp/b6.toml
./strata scene balls --size 2 -o /tmp/b2.toml && sed -i -e 's/^width = .*/width = 1024/' -e 's/^height = .*/height = 1024/' /tmp/b2.toml
for r in 1 2; do for b in strata.old strata; do for s in b2 b6; do
  ./$b bench /tmp/$s.toml --backend cuda --backend wgpu --layout bvh --renders 5 --reference-max-work 1 --json "$1/$b-$s-$r.json" > "$1/$b-$s-$r.txt" 2>&1
  echo "$b $s $r rc=$? $SECONDS s" >> "$1/summary.txt"
done; done; done
B6
part check 240 gpu-check.sh
part b6 70 /tmp/b6.sh
part quick 80 quick.sh
part bvh 110 bvh.sh
cat "$OUT/card.txt"; for n in check b6 quick bvh; do echo "== $n"; grep -hv "^PASS" /tmp/logs/$n/summary.txt 2>/dev/null | head -30; done
