#!/usr/bin/env bash
# `strata view`'s real window under Xvfb, presented through Mesa's lavapipe and driven by
# synthetic input (xdotool): two '-' (3 bounces -> 1), a left-button drag (the camera
# orbits), 'h' (overlay hidden), 'p' (the frame written as view_0000.png with its camera
# and knobs as view_0000.toml), a screenshot of the screen, Escape. The written PNG and
# the window's pixels in the screenshot must both match `strata render view_0000.toml`
# (the same camera and knobs; >= 99.9% of pixels within 1/255), the saved scene must hold
# 1 bounce and a moved camera, and the screenshot must not match the scene's own camera
# at 1 bounce (the drag took effect). Exit 3: SKIPPED (no Xvfb/xdotool/imagemagick and no
# root to install them). `bash ci/view.sh [BACKEND]`: wgpu (the default; its frames go
# into the window's texture on the device) or cpu (rendered on the viewer's worker thread
# and uploaded). Called by ci/test.sh for both; takes a minute or two on lavapipe.
set -euo pipefail
cd "$(dirname "$0")/.."

need() { command -v Xvfb >/dev/null && command -v xdotool >/dev/null && command -v import >/dev/null; }
if ! need && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "== installing xvfb, xdotool and imagemagick for the viewer's window test"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb xdotool imagemagick >/dev/null) ||
        echo "warning: could not install xvfb, xdotool and imagemagick"
fi
if ! need; then
    echo "SKIPPED: the viewer's window test needs Xvfb, xdotool and imagemagick's import (not a pass)"
    exit 3
fi

backend=${1:-wgpu}
strata=${STRATA:-target/release/strata}
[ -x "$strata" ] || cargo build --release --quiet -p strata --bin strata
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
work=$(mktemp -d)
pids=()
cleanup() {
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT

# A display number not in use.
n=97
while [ -e /tmp/.X11-unix/X$n ] || [ -e /tmp/.X$n-lock ]; do n=$((n + 1)); done
Xvfb ":$n" -screen 0 1024x768x24 -nolisten tcp >"$work/xvfb.log" 2>&1 &
pids+=($!)
export DISPLAY=":$n"
for _ in $(seq 50); do xdotool getdisplaygeometry >/dev/null 2>&1 && break; sleep 0.2; done
xdotool getdisplaygeometry >/dev/null || { cat "$work/xvfb.log"; echo "FAIL: Xvfb did not start"; exit 1; }

scene=scenes/paper51.toml
size=256x256
"$strata" view "$scene" --backend "$backend" --size "$size" --shots "$work/shots" >"$work/view.log" 2>&1 &
view=$!
pids+=($view)
wid=$(timeout 120 xdotool search --sync --name "strata view" | head -1) ||
    { cat "$work/view.log"; echo "FAIL: no viewer window within 120 s"; exit 1; }
# Keys go through XTEST to the focused window: `xdotool key --window` sends XSendEvent
# events, which winit ignores as synthetic.
xdotool windowfocus --sync "$wid"
eval "$(xdotool getwindowgeometry --shell "$wid")"
sleep 3
for key in minus minus; do
    xdotool key "$key"
    sleep 1
done
# A drag from the window's centre 60 pixels right: the camera orbits its look-at point.
xdotool mousemove --window "$wid" 128 128 mousedown 1
for dx in 10 20 30 40 50 60; do
    xdotool mousemove --window "$wid" $((128 + dx)) 128
    sleep 0.2
done
xdotool mouseup 1
sleep 1
xdotool key h
sleep 3
xdotool key p
sleep 3
import -window root -crop "$size+$X+$Y" +repage "$work/window.png"
import -window root "$work/screen.png"
xdotool key Escape
rc=0
timeout 60 tail --pid="$view" -f /dev/null || { cat "$work/view.log"; echo "FAIL: the viewer did not quit on Escape"; exit 1; }
wait "$view" || rc=$?
cat "$work/view.log"
[ "$rc" = 0 ] || { echo "FAIL: strata view exited $rc"; exit 1; }

shot="$work/shots/view_0000.png"
saved="$work/shots/view_0000.toml"
[ -f "$shot" ] && [ -f "$saved" ] || { echo "FAIL: P wrote no $shot and $saved"; exit 1; }
grep -qx 'max_bounces = 1' "$saved" || { cat "$saved"; echo "FAIL: the '-' keys did not take the bounces to 1"; exit 1; }
# The render command the saved scene's header names (its camera, knobs and backend).
command=$(sed -n 's/^#   strata render //p' "$saved")
[ -n "$command" ] || { head -3 "$saved"; echo "FAIL: $saved names no render command"; exit 1; }
# shellcheck disable=SC2086 # the header's options, one word each
"$strata" render $command -o "$work/same.png" 2>/dev/null
# The scene's own camera at the window's size (frame 0 of the headless loop).
"$strata" view "$scene" --backend "$backend" --size "$size" --bounces 1 --frames 1 --record "$work/unmoved" >/dev/null 2>&1
cp "$work/unmoved/frame_0000.png" "$work/unmoved.png"
echo "== the P key's PNG against strata render of its saved camera"
"$strata" compare "$shot" "$work/same.png" --clamp --min-within 0.999
echo "== the window's pixels (a screenshot) against strata render of the saved camera"
"$strata" compare "$work/window.png" "$work/same.png" --clamp --min-within 0.999
if "$strata" compare "$work/window.png" "$work/unmoved.png" --clamp --min-within 0.999 >/dev/null 2>&1; then
    echo "FAIL: the window matches the scene's own camera: the drag did not orbit it"
    exit 1
fi
mkdir -p target
cp "$work/screen.png" target/view-screen.png
echo "== ci/view.sh $backend: the window presented the frame and the keys and the drag worked (screenshot: target/view-screen.png)"
