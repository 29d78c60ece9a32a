#!/usr/bin/env bash
# The CPU figures of docs/benchmarks.md: the sequential recursive f64 baseline (the
# paper's CPU reference) and the layered CPU backend on paper51, median of N whole renders,
# printed as a markdown section with the machine and the commands.
# Usage: ci/bench-cpu.sh [renders=5] [strata binary=target/release/strata]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-5}
bin=${2:-target/release/strata}
[ -x "$bin" ] || cargo build --release -q
scene=scenes/paper51.toml
rec=$("$bin" bench $scene --algorithm recursive --renders "$n")
lay=$("$bin" bench $scene --backend cpu --renders "$n")
med() { awk '/^(layered|recursive) / { print $(NF-5); exit }'; }
r=$(echo "$rec" | med)
l=$(echo "$lay" | med)
cat <<MD
Machine: $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), load average $(cut -d' ' -f1-3 /proc/loadavg) at start; $(date -u +%Y-%m-%d).

    $bin bench $scene --algorithm recursive --renders $n
$(echo "$rec" | sed 's/^/    /')

    $bin bench $scene --backend cpu --renders $n
$(echo "$lay" | sed 's/^/    /')

Median whole render: recursive (f64, 1 thread) $r ms, layered CPU (f32, rayon) $l ms:
layered is $(awk -v r="$r" -v l="$l" 'BEGIN { printf "%.2f", r / l }')x the speed of recursive.
MD
