#!/usr/bin/env bash
# Device call: each part's logs land in $OUT as a tgz as soon as the part ends.
set -u
cd /tmp && tar xJf "$OLDPWD/.gpu/pkg.txz" && cd /tmp/pkg
export XDG_RUNTIME_DIR=$(mktemp -d)
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/card.txt"
part() {  # part NAME SECONDS SCRIPT [ENV...]
  local name="$1" secs="$2" script="$3"; shift 3
  env "$@" timeout "$secs" bash "$script" "/tmp/logs/$name" > "/tmp/logs/$name.out" 2>&1
  echo "$name rc=$? at $SECONDS s" >> "$OUT/card.txt"
  rm -f /tmp/logs/$name/*.pfm /tmp/logs/$name/*.png /tmp/logs/$name/*.toml; rm -rf /tmp/logs/$name/work
  (cd /tmp/logs && tar czf "$OUT/$name.tgz" "$name" "$name.out")
}
mkdir -p /tmp/logs
part ab 100 ab2.sh
part check 210 gpu-check.sh
part walk 80 gpu-bvh-walk.sh
part bvh 70 bvh.sh
left=$((575 - SECONDS)); [ $left -gt 15 ] && part ncu $left ncu2.sh
cat "$OUT/card.txt"; for n in ab check walk bvh ncu; do echo "== $n"; grep -hv "^PASS" /tmp/logs/$n/summary.txt 2>/dev/null | head -40; done
