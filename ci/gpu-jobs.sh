#!/usr/bin/env bash
# Tiles, frames and devices on the GPU machine (docs/jobs.md), from the folder
# ci/package-gpu-check.sh makes (or a checkout after `cargo build --release`):
#
#   bash gpu-jobs.sh LOGDIR
#
# Steps, each logged to LOGDIR/<step>.log and summed up in LOGDIR/summary.txt:
#   1. same-*: bit-for-bit checks on CUDA at small sizes: mirrors and paper51 whole vs
#      `--devices all --band-rows 1|7|64`, vs 7 `--tile` jobs assembled; the frames of a
#      camera path (one session, the camera updated in place; and on `--devices all`) vs
#      still renders of each frame's camera
#   2. split-*: the cost of splitting on one GPU: paper51 at 8192x8192 with 64 bounces
#      rendered whole, as 64 `--tile` jobs run one after another and assembled, as 8 jobs
#      of 8 tiles each (`--tile A..B/64`, split-tasks) assembled, and with `--devices 0
#      --band-rows 128` (64 bands); the four images must be the same bytes;
#      LOGDIR/split.txt has the wall times, each split's cost over the whole render and
#      the start-up a process costs (the 64 jobs' wall less the 8 jobs', over 56)
#   3. bench-devices: `strata bench` of that scene on CUDA (naive layout), one device as
#      `render` opens it beside `--devices 0 --band-rows 128` (LOGDIR/bench-devices.json;
#      RENDERS, default 3, after one warm-up)
# Options by environment: BUDGET_S (540: the seconds all steps may take together; a step
# past it is killed and noted FAIL, later ones SKIPPED), SIZE (8192), BOUNCES (64),
# TILES (64), BACKEND (cuda; `BACKEND=cpu SIZE=256 BOUNCES=4 TILES=8` runs the same steps
# on a machine without a GPU). Exit status 1 when any step failed or was skipped.
set -uo pipefail

[ $# -ge 1 ] || { echo "usage: $0 LOGDIR" >&2; exit 2; }
logs="$1"
mkdir -p "$logs"
logs="$(cd "$logs" && pwd)"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ -x "$here/strata" ]; then
  root="$here"; strata="${STRATA_BIN:-$here/strata}"
else
  root="$(cd "$here/.." && pwd)"; strata="${STRATA_BIN:-$root/target/release/strata}"
fi
scenes_dir="$root/scenes"
budget="${BUDGET_S:-540}"
size="${SIZE:-8192}"
bounces="${BOUNCES:-64}"
tiles="${TILES:-64}"
backend="${BACKEND:-cuda}"
. "$here/gpu-steps.sh"
work="$logs/work"
rm -rf "$work"; mkdir -p "$work"
t_start=$SECONDS

# timed NAME FUNCTION ARGS...: `step` of a function of this script (run by a child bash,
# which `timeout` can kill with whatever it started) under what is left of the budget.
timed() {
  local left=$((budget - (SECONDS - t_start)))
  if [ "$left" -le 0 ]; then skipped "$1" "over the ${budget} s budget"; return 1; fi
  local name="$1"; shift
  step "$name" timeout "$left" bash -c '"$@"' _ "$@"
}
export strata work backend bounces tiles size scenes_dir

{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; "$strata" --version; "$strata" devices; } \
  >"$logs/device.log" 2>&1 || note "NOTE    device: nvidia-smi or strata devices failed (see device.log)"

# 1. bit-for-bit checks at small sizes
same_devices() {
  local scene="$1" d="$work/dev"; mkdir -p "$d"
  "$strata" render "$scene" --backend "$backend" -o "$d/whole.pfm" || return 1
  for rows in 1 7 64; do
    "$strata" render "$scene" --backend "$backend" --devices all --band-rows $rows -o "$d/b$rows.pfm" || return 1
    cmp "$d/whole.pfm" "$d/b$rows.pfm" || { echo "--band-rows $rows differs"; return 1; }
  done
  rm -f "$d"/t*.pfm "$d"/t*.pfm.json
  for i in $(seq 0 6); do "$strata" render "$scene" --backend "$backend" --tile $i/7 -o "$d/t$i.pfm" || return 1; done
  "$strata" assemble "$d"/t*.pfm -o "$d/out.pfm" && cmp "$d/whole.pfm" "$d/out.pfm" && echo SAME
}
export -f same_devices
for s in mirrors paper51; do timed "same-devices-tiles-$s" same_devices "$scenes_dir/$s.toml"; done

# The camera path of docs/jobs.md on scenes/mirrors.toml; the still scene of frame f has
# the frame's camera (position x = f, z = -7 + f; fov 45 + 2 f) as its [camera].
same_frames() {
  local d="$work/frames"; mkdir -p "$d"
  { cat "$scenes_dir/mirrors.toml"; printf '\n[[camera.key]]\nframe = 0\nposition = [0.0, 1.5, -7.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[camera.key]]\nframe = 4\nposition = [4.0, 1.5, -3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y_deg = 53.0\n'; } >"$d/path.toml"
  "$strata" render "$d/path.toml" --backend "$backend" --frames 0..4 -o "$d/f%d.pfm" || return 1
  "$strata" render "$d/path.toml" --backend "$backend" --frames 0..4 --devices all --band-rows 7 -o "$d/g%d.pfm" || return 1
  for f in 0 1 2 3 4; do
    awk -v f=$f '/^\[camera\]/{c=1} /^\[render\]/{c=0}
      c && /^position/{print "position = [" f ".0, 1.5, " (-7 + f) ".0]"; next}
      c && /^fov_y_deg/{print "fov_y_deg = " (45 + 2 * f) ".0"; next} {print}' \
      "$scenes_dir/mirrors.toml" >"$d/still$f.toml"
    "$strata" render "$d/still$f.toml" --backend "$backend" -o "$d/still$f.pfm" || return 1
    cmp "$d/f$f.pfm" "$d/still$f.pfm" || { echo "frame $f differs from its still"; return 1; }
    cmp "$d/g$f.pfm" "$d/still$f.pfm" || { echo "frame $f on --devices all differs from its still"; return 1; }
  done
  echo SAME
}
export -f same_frames
timed same-frames same_frames

# 2. the cost of splitting: wall seconds of each way, and strata's own render times
big="$work/paper51_${size}.toml"
sed -e "s/^width = .*/width = $size/" -e "s/^height = .*/height = $size/" "$scenes_dir/paper51.toml" >"$big"
export big
now() { date +%s.%N; }
# since T0: seconds from T0 (a `now`) to now.
since() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.2f", b - a}'; }
# over A B: how much longer B is than A, in percent.
over() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%+.1f%%", 100 * (b - a) / a}'; }
# ms RENDER-LOG: the sum of the render times ("NNN.N ms -> OUT") strata logged.
ms() { grep -o '[0-9.]* ms ->' "$1" | awk '{s += $1} END {printf "%.1f", s}'; }
split_whole() {
  local t0; t0=$(now)
  "$strata" render "$big" --backend "$backend" --bounces "$bounces" -o "$work/whole.pfm" 2>"$work/whole.err" || { cat "$work/whole.err"; return 1; }
  cat "$work/whole.err"
  echo "wall $(since "$t0")" >"$work/whole.time"
}
split_tiles() {
  local t0 t1 i; mkdir -p "$work/tiles"; t0=$(now); : >"$work/tiles.err"
  for i in $(seq 0 $((tiles - 1))); do
    "$strata" render "$big" --backend "$backend" --bounces "$bounces" --tile $i/$tiles -o "$work/tiles/t$i.pfm" 2>>"$work/tiles.err" || { cat "$work/tiles.err"; return 1; }
  done
  t1=$(now)
  "$strata" assemble "$work"/tiles/t*.pfm -o "$work/tiles.pfm" || return 1
  echo "wall $(since "$t0") renders $(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b - a}')" >"$work/tiles.time"
  tail -1 "$work/tiles.err"
  cmp "$work/whole.pfm" "$work/tiles.pfm" && echo SAME
}
split_devices() {
  local t0 rows=$(( (size + tiles - 1) / tiles )); t0=$(now)
  "$strata" render "$big" --backend "$backend" --bounces "$bounces" --devices 0 --band-rows $rows -o "$work/devices.pfm" 2>"$work/devices.err" || { cat "$work/devices.err"; return 1; }
  echo "wall $(since "$t0")" >"$work/devices.time"
  cat "$work/devices.err"
  cmp "$work/whole.pfm" "$work/devices.pfm" && echo SAME
}
# 8 processes of 8 tiles each: the same tiles, 56 process starts fewer.
split_tasks() {
  local t0 t1 k per=$((tiles / 8)); mkdir -p "$work/tasks"; t0=$(now); : >"$work/tasks.err"
  for k in $(seq 0 7); do
    "$strata" render "$big" --backend "$backend" --bounces "$bounces" --tile "$((k * per))..$((k * per + per - 1))/$tiles" -o "$work/tasks/t%04d.pfm" 2>>"$work/tasks.err" || { cat "$work/tasks.err"; return 1; }
  done
  t1=$(now)
  "$strata" assemble "$work"/tasks/t*.pfm -o "$work/tasks.pfm" || return 1
  echo "wall $(since "$t0") renders $(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b - a}')" >"$work/tasks.time"
  grep 'in one session' "$work/tasks.err"
  cmp "$work/whole.pfm" "$work/tasks.pfm" && echo SAME
}
export -f now since ms split_whole split_tiles split_tasks split_devices
if timed split-whole split_whole; then
  timed split-tiles split_tiles
  rm -rf "$work/tiles"
  timed split-tasks split_tasks
  rm -rf "$work/tasks"
  timed split-devices split_devices
  {
    echo "paper51 ${size}x${size}, $bounces bounces, $backend, $(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)"
    w=$(awk '{print $2}' "$work/whole.time")
    # render ms: strata's own figure (the render, without loading the scene or writing).
    echo "whole: wall $w s, render $(ms "$work/whole.err") ms"
    if [ -f "$work/tiles.time" ]; then
      t=$(awk '{print $2}' "$work/tiles.time")
      echo "$tiles tiles + assemble: wall $t s ($(over "$w" "$t") over whole), tile jobs $(awk '{print $4}' "$work/tiles.time") s, tile renders $(ms "$work/tiles.err") ms in all"
    fi
    if [ -f "$work/tasks.time" ]; then
      k=$(awk '{print $2}' "$work/tasks.time")
      echo "8 jobs of $((tiles / 8)) tiles + assemble: wall $k s ($(over "$w" "$k") over whole), tile renders $(ms "$work/tasks.err") ms in all"
      if [ -f "$work/tiles.time" ]; then
        echo "process start-up: $(awk -v a="$(awk '{print $4}' "$work/tiles.time")" -v b="$(awk '{print $4}' "$work/tasks.time")" -v n="$tiles" 'BEGIN {printf "%.3f", (a - b) / (n - 8)}') s a process (the $tiles jobs' renders less the 8 jobs', over $((tiles - 8)))"
      fi
    fi
    if [ -f "$work/devices.time" ]; then
      v=$(awk '{print $2}' "$work/devices.time")
      echo "--devices 0, $tiles bands: wall $v s ($(over "$w" "$v") over whole), render $(ms "$work/devices.err") ms"
    fi
  } | tee "$logs/split.txt" | tee -a "$summary"
else
  skipped split-tiles "the whole render failed"; skipped split-tasks "the whole render failed"
  skipped split-devices "the whole render failed"
fi
rm -f "$work"/*.pfm
rows=$(( (size + tiles - 1) / tiles ))
layout=(--layout naive); [ "$backend" = cpu ] && layout=()   # the CPU has one sphere loop
timed bench-devices "$strata" bench "$big" --backend "$backend" "${layout[@]}" --bounces "$bounces" \
  --devices 0 --band-rows "$rows" --renders "${RENDERS:-3}" --json "$logs/bench-devices.json"
note "gpu-jobs: $((SECONDS - t_start)) s of the ${budget} s budget"
exit $status
