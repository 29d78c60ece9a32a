#!/usr/bin/env bash
# Device call 2 (same warm machine): the full benchmark, the sweeps and the sphereflake checks.
set -u
[ -d /tmp/pkg ] || { cd /tmp && tar xJf "$OLDPWD/.gpu/pkg.txz"; }
cd /tmp/pkg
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
part bench 205 gpu-bench.sh SKIP_SWEEPS=1 OTHER_RENDERS=10 STEP_BUDGET_S=190
part sweeps 235 gpu-bench.sh ONLY_SWEEPS=1 STEP_BUDGET_S=215
part bvh 120 bvh.sh
cat "$OUT/card.txt"; for n in bench sweeps bvh; do echo "== $n"; grep -hv "^PASS" /tmp/logs/$n/summary.txt 2>/dev/null | head -30; done
