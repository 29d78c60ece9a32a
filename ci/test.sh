#!/usr/bin/env bash
# The test command of the README, and what .ci/run calls: formatting, lints, the shipped
# PTX against its sources, and every test of the workspace (CPU, and wgpu on whatever
# adapter the machine has: Mesa's lavapipe where nothing better exists).
set -euo pipefail
cd "$(dirname "$0")/.."

# wgpu needs a Vulkan driver; on a machine without a GPU that is Mesa's lavapipe.
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "== installing mesa-vulkan-drivers (lavapipe) for the wgpu tests"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers >/dev/null) ||
        echo "warning: could not install mesa-vulkan-drivers; the wgpu tests will fail without an adapter"
fi

# The report's plots draw text with a TrueType font found at run time (no fontconfig).
if ! ls /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "== installing fonts-dejavu-core for the report's plots"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq fonts-dejavu-core >/dev/null) ||
        echo "warning: could not install fonts-dejavu-core; the report tests will fail without a font"
fi

# Mesa's Vulkan drivers complain on every adapter query when this is unset (as under CI).
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --release -- -D warnings
echo "== ci/build-ptx.sh --check (the shipped PTX is what kernels-ptx gives)"
ptx_rc=0
bash ci/build-ptx.sh --check || ptx_rc=$?
case "$ptx_rc" in
    0) ;;
    3) echo "SKIPPED: shipped PTX not verified: no nightly toolchain / rust-src here (not a pass)" ;;
    *) exit "$ptx_rc" ;;
esac
echo "== cargo test"
cargo test --workspace --release
# skipped_or_failed NAME RC: a script's exit 3 is its own "SKIPPED ... (not a pass)" line.
skipped_or_failed() { [ "$2" = 3 ] || { echo "$1 failed (exit $2)"; exit "$2"; }; }
echo "== ci/slurm.sh (docs/jobs.md's Slurm jobs on a real one-node Slurm, and their failures)"
rc=0; bash ci/slurm.sh target/release/strata || rc=$?
[ "$rc" = 0 ] || skipped_or_failed ci/slurm.sh "$rc"
echo "== ci/k8s-check.sh (docs/jobs.md's Kubernetes Jobs against the API's types, and their commands)"
rc=0; bash ci/k8s-check.sh target/release/strata || rc=$?
[ "$rc" = 0 ] || skipped_or_failed ci/k8s-check.sh "$rc"
echo "== ci/view.sh (strata view's window under Xvfb on lavapipe, driven by xdotool; docs/view.md)"
for view_backend in wgpu cpu; do
    view_rc=0
    bash ci/view.sh "$view_backend" || view_rc=$?
    case "$view_rc" in
        0) ;;
        3) ;; # ci/view.sh said SKIPPED and why
        *) exit "$view_rc" ;;
    esac
done
echo "== strata stress (the stress suite on the CPU and wgpu: lavapipe here; docs/stability.md)"
cargo run --release --quiet -- stress scenes/stress --backend cpu,wgpu --json target/stress.json >target/stress.txt ||
    { cat target/stress.txt; exit 1; }
echo "== the renderer without the benchmark (--no-default-features --features cuda,wgpu)"
cargo build --release -p strata --no-default-features --features cuda,wgpu --lib --bins
if cargo tree -p strata --no-default-features --features cuda,wgpu -e normal | grep -E "plotters|nv-flip"; then
    echo "the renderer without the bench feature still depends on the crates above"; exit 1
fi
echo "== cargo bench --no-run (the criterion benchmark builds; it is not timed in CI)"
cargo bench -p strata --bench stages --no-run
