#!/usr/bin/env bash
# Builds the CUDA kernels (kernels-ptx, feature-gated entry points in src/entry.rs) to PTX
# with rustc's own nvptx64 target on nightly, checks the PTX, and writes the two shipped
# modules that the host embeds with include_str! (so a stable build without nightly still
# has the CUDA backend):
#   kernels-ptx/ptx/strata_kernels.ptx           the sphere test fixed to robust roots in f32
#   kernels-ptx/ptx/strata_kernels_any_test.ptx  feature any-sphere-test: the test read from
#                                                Params (--intersect textbook, --precision f64)
# Both hold the same entry points (the registry's) with the same parameters.
#
#   ci/build-ptx.sh           rebuild and overwrite the shipped PTX
#   ci/build-ptx.sh --check   rebuild into a temporary directory; fail if a shipped
#                             module differs from what the sources give
#
# Exit codes: 0 ok; 1 a check failed (or the shipped file is stale); 2 usage;
# 3 SKIPPED: the nightly toolchain, rust-src or the nvptx target is missing here, so
# nothing was checked (CI must report this as skipped, never as passed).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# sm_70 PTX: the driver JIT-compiles it for every GPU from Volta to Hopper (and later).
arch="sm_70"

mode=build
case "${1:-}" in
  "") ;;
  --check) mode=check ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac

skip() {
  echo "build-ptx: SKIPPED: $*" >&2
  echo "build-ptx: install with: rustup toolchain install nightly && rustup component add rust-src llvm-tools --toolchain nightly" >&2
  exit 3
}
command -v rustup >/dev/null 2>&1 || skip "rustup is not installed"
rustup run nightly rustc --version >/dev/null 2>&1 || skip "the nightly toolchain is not installed"
sysroot="$(rustup run nightly rustc --print sysroot)"
[ -d "$sysroot/lib/rustlib/src/rust/library/core" ] || skip "rust-src is not installed for nightly"

# Every entry point, from the registry the host launches them by, as its table prints it
# (kernels-ptx/examples/stage_table.rs; kernels-ptx's tests check the table against the
# shipped PTX and entry.rs both ways). Built for the host with the default toolchain.
table="$(cd "$root" && cargo run --release -q -p strata-kernels --example stage_table)" ||
  { echo "build-ptx: FAILED: could not print the registry's stage table" >&2; exit 1; }
mapfile -t kernels < <(printf '%s\n' "$table" | cut -d' ' -f1)
[ "${#kernels[@]}" -gt 0 ] || { echo "build-ptx: FAILED: the registry's stage table is empty" >&2; exit 1; }

if [ "$mode" = check ]; then
  target_dir="$(mktemp -d)"
  trap 'rm -rf "$target_dir"' EXIT
else
  target_dir="$root/target/ptx"
fi

# panic=immediate-abort (also applied to build-std's core) turns every panic, bounds
# checks included, into an inline `trap`: no extern panic function is left to link, which
# matters because there is no linker step (llvm-bitcode-linker is not available).
# build_module NAME FEATURES: builds, checks and ships (or compares) kernels-ptx/ptx/NAME.ptx.
# One target directory per module, so that the newest .s below is this module's. (Called
# in a || list, where set -e is off: every step checks its own status.)
build_module() {
  local shipped="$root/kernels-ptx/ptx/$1.ptx" features="$2"
  local out_dir="$target_dir/$1/nvptx64-nvidia-cuda/release/deps"
  (
    cd "$root/kernels-ptx"
    RUSTFLAGS="-Zunstable-options -Cpanic=immediate-abort" CARGO_TARGET_DIR="$target_dir/$1" \
      cargo +nightly rustc --release --quiet -Zbuild-std=core --features="$features" \
        --target nvptx64-nvidia-cuda -- -C target-cpu="$arch" --emit=asm
  ) || { echo "build-ptx: FAILED: cargo could not build $1" >&2; return 1; }
  # The newest: cargo leaves an up-to-date .s in place when nothing changed.
  local built
  built="$(ls -t "$out_dir"/strata_kernels-*.s 2>/dev/null | head -n1)"
  [ -n "$built" ] || { echo "build-ptx: FAILED: no PTX was written under $out_dir" >&2; return 1; }

  local fail=0
  bad() { echo "build-ptx: FAILED: $*" >&2; fail=1; }
  grep -q "^\.target $arch" "$built" || bad "PTX does not target $arch"
  for k in "${kernels[@]}"; do
    grep -Eq "^\.visible \.entry $k\(" "$built" || bad "kernel '$k' is missing from the PTX"
  done
  # Stack frames (spilled arrays, by-value copies): slow local memory, and a sign of code
  # that did not get optimised as expected. Allowed on purpose in the bvh layout's kernels
  # only: their traversal stack (kernels-ptx/src/stages/bvh.rs, 2 x 32 words per thread,
  # never zeroed) is indexed at run time, which registers cannot be; anywhere else local
  # memory is still a failure, the stackless walk's kernels (*_bvh_stackless*) included:
  # they exist to need none.
  local local_ok="intersect_bvh shadows_bvh intersect_bvh_listed shadows_bvh_listed"
  if awk -v ok=" $local_ok " '
    /^\.visible \.entry / { name = $3; sub(/\(.*/, "", name) }
    /\.local\b|ld\.local|st\.local|__local_depot/ && index(ok, " " name " ") == 0 {
      print FILENAME ":" FNR ": (" name ") " $0; found = 1
    }
    END { exit !found }' "$built"; then
    bad "PTX uses local memory (stack) outside the bvh kernels ($local_ok)"
  fi
  # No linker runs after this: any call to or declaration of an outside function fails to
  # load. (`.extern .shared` is the dynamic shared memory of the incremental and hybrid
  # intersect kernels, sized at launch: that one is expected.)
  if grep -nE '^\s*\.extern' "$built" | grep -v '\.extern \.shared '; then bad "PTX declares extern symbols"; fi
  if grep -nE '\bcall(\.uni)?\b' "$built"; then bad "PTX has calls"; fi
  # Software math: libdevice functions, or approximate division / square root where the
  # stages ask for IEEE f32 (sqrt.rn, div.rn).
  if grep -nE '__nv_|div\.(approx|full)\.f32|sqrt\.approx\.f32|rcp\.approx\.f32' "$built"; then
    bad "PTX has software or approximate sqrt/div"
  fi
  [ "$fail" = 0 ] || return 1

  if [ "$mode" = check ]; then
    if ! cmp -s "$built" "$shipped"; then
      echo "build-ptx: FAILED: $shipped is stale: the sources give a different PTX; run ci/build-ptx.sh and commit it" >&2
      diff -u "$shipped" "$built" | head -n 40 >&2 || true
      return 1
    fi
    echo "build-ptx: ok: the shipped PTX matches the sources ($(wc -l <"$shipped") lines)"
  else
    cp "$built" "$shipped"
    echo "build-ptx: wrote $shipped ($(wc -l <"$shipped") lines)"
  fi
}

status=0
build_module strata_kernels "" || status=1
build_module strata_kernels_any_test any-sphere-test || status=1
exit "$status"
