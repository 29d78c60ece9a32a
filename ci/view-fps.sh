#!/usr/bin/env bash
# Frames per second of `strata view`'s render loop, headless (`--frames N --no-write`:
# each frame of an orbit rendered and read back, nothing written, no window, no X server)
# at 512x512, 1024x1024 and 1920x1080, for scenes/paper51.toml and SPD's balls at size 4,
# on each backend named, as a markdown table:
#   bash ci/view-fps.sh [BACKENDS] [FRAMES] [STRATA]
# BACKENDS: comma-separated, default cuda,wgpu; FRAMES defaults to 200; STRATA to the
# checkout's target/release/strata, or the GPU check package's strata beside this script
# (ci/package-gpu-check.sh copies it there; no cargo is run). In the package, wgpu's
# Vulkan loader is set up as gpu-check.sh does (gpu-steps.sh).
# A backend that cannot open is a row saying so, and the exit status is 1.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ -x "$here/strata" ]; then root="$here"; else root="$(cd "$here/.." && pwd)"; fi
backends=${1:-cuda,wgpu}
frames=${2:-200}
strata=${3:-}
[ -n "$strata" ] || { [ -x "$here/strata" ] && strata="$here/strata" || strata="$root/target/release/strata"; }
[ -x "$strata" ] || { echo "no $strata: build it (cargo build --release) or name the binary" >&2; exit 2; }
cd "$root"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ -f "$here/gpu-steps.sh" ] && [ -d "$here/.gl" ] && [[ ,$backends, == *,wgpu,* ]]; then
    logs="$work" && . "$here/gpu-steps.sh" && vulkan_loader
fi
"$strata" scene balls --size 4 -o "$work/balls4.toml" 2>/dev/null
rc=0
echo "| scene | size | backend | fps | wall ms (median) | device ms (median) |"
echo "|---|---|---|---:|---:|---:|"
for backend in ${backends//,/ }; do
    for scene in scenes/paper51.toml "$work/balls4.toml"; do
        name=$(basename "$scene" .toml)
        for size in 512x512 1024x1024 1920x1080; do
            if line=$("$strata" view "$scene" --backend "$backend" --size "$size" --frames "$frames" --no-write 2>"$work/err"); then
                fps=$(sed -n 's/.*then \([0-9.]*\) fps.*/\1/p' <<<"$line")
                wall=$(sed -n 's/.*wall \([0-9.]*\) ms median.*/\1/p' <<<"$line")
                device=$(sed -n 's/.*device \([0-9.]*\) ms median.*/\1/p' <<<"$line")
                echo "| $name | $size | $backend | ${fps:-?} | ${wall:-?} | ${device:-not measured} |"
            else
                echo "| $name | $size | $backend | failed: $(tail -1 "$work/err") | | |"
                rc=1
            fi
        done
    done
done
exit "$rc"
