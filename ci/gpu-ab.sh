#!/usr/bin/env bash
# Before/after of two strata binaries on the same GPU, interleaved so that drift of the
# card's clocks falls on both, from the folder ci/package-gpu-check.sh makes:
#
#   bash gpu-ab.sh BASE NEW LOGDIR [SCENE...]     (scenes: names in scenes/, default paper51)
#
# For each round (ROUNDS, default 2) and scene, BASE then NEW run `strata bench` of the CUDA
# rows (layouts naive, incremental, hybrid; pipelines split, fused, mega; float and 8-bit,
# RENDERS renders, default 30), each into LOGDIR/<binary>-<scene>-<round>.json and .txt.
# Extra bench options by environment: BENCH_ARGS (e.g. "--backend wgpu"). BASE and NEW
# need different file names without a "-" (strata.base, strata): the logs are named by
# them. The medians as a table: python3 gpu-ab-table.py LOGDIR BASE NEW. Exit status 1
# if a bench failed.
set -uo pipefail
[ $# -ge 3 ] || { echo "usage: $0 BASE NEW LOGDIR [SCENE...]" >&2; exit 2; }
base="$1" new="$2" logs="$3"; shift 3
scenes=("${@:-paper51}")
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$logs"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
sel=(--backend cuda --layout naive --layout incremental --layout hybrid --pipeline split
  --pipeline fused --pipeline mega --rgb8 --renders "${RENDERS:-30}" --reference-renders 1)
# shellcheck disable=SC2206
extra=(${BENCH_ARGS:-})
fail=0
for round in $(seq 1 "${ROUNDS:-2}"); do
  for s in "${scenes[@]}"; do
    for b in "$base" "$new"; do
      name="$(basename "$b")-$s-$round"
      "$b" bench "$here/scenes/$s.toml" "${sel[@]}" "${extra[@]}" --json "$logs/$name.json" \
        >"$logs/$name.txt" 2>&1
      rc=$?
      [ $rc -eq 0 ] || { echo "gpu-ab: $name failed (see $name.txt)" >&2; fail=1; }
      echo "$name rc=$rc at $SECONDS s" >>"$logs/summary.txt"
    done
  done
done
exit $fail
