#!/usr/bin/env bash
# docs/jobs.md's Kubernetes Jobs (ci/jobs/indexed-job.yaml) without a cluster:
#   1. validated against the Kubernetes API's types (the Python kubernetes client's
#      V1Job, strictly: ci/k8s-check.py validate), and deliberately broken copies (an
#      unknown field, a mistyped one, a missing required one) refused;
#   2. each pod's command run as the pod would run it, JOB_COMPLETION_INDEX set (BACKEND=cpu
#      here), each index writing its own tiles; the assemble Job's command joins them into
#      the one-process render, bit for bit.
#
#   bash ci/k8s-check.sh [STRATA]      (STRATA: the binary; target/release/strata by default)
#
# The client is installed with pip into a virtual environment under target/. Exit 0: every
# check passed; 1: a check failed; 3: skipped (the client could not be installed), with a
# "SKIPPED ... (not a pass)" line.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
strata="$(realpath "${1:-$root/target/release/strata}")"
manifest="$root/ci/jobs/indexed-job.yaml"
[ -x "$strata" ] || { echo "ci/k8s-check.sh: no strata binary at $strata" >&2; exit 1; }

venv="$root/target/k8s-venv"
if ! "$venv/bin/python" -c 'import kubernetes, yaml' 2>/dev/null; then
    echo "== installing the kubernetes Python client into $venv"
    if ! { python3 -m venv "$venv" && "$venv/bin/pip" install -q kubernetes==37.0.3; }; then
        echo "SKIPPED: ci/k8s-check.sh: could not install the kubernetes Python client (not a pass)"
        exit 3
    fi
fi
py="$venv/bin/python"
echo "kubernetes client $("$py" -c 'import kubernetes; print(kubernetes.__version__)')"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== 1. the manifest against kubernetes.client.V1Job"
"$py" "$root/ci/k8s-check.py" validate "$manifest"
# broken NAME SED-EXPRESSION EXPECTED-MESSAGE: a copy with one change must be refused so.
broken() {
    sed -e "$2" "$manifest" >"$work/$1.yaml"
    cmp -s "$manifest" "$work/$1.yaml" && fail "$1: the edit changed nothing"
    if "$py" "$root/ci/k8s-check.py" validate "$work/$1.yaml" >/dev/null 2>"$work/$1.err"; then
        fail "$1: the broken copy was accepted"
    fi
    grep -qF "$3" "$work/$1.err" || fail "$1: expected '$3' in: $(cat "$work/$1.err")"
    echo "refused, $1: $(grep -F "$3" "$work/$1.err" | head -1)"
}
broken unknown-field 's/completionMode: Indexed/completionMod: Indexed/' \
    "Job.spec.completionMod: unknown field of V1JobSpec"
broken mistyped-field 's/completions: 8/completions: "8"/' \
    "Job.spec.completions: int expected, got str '8'"
broken missing-required '/mountPath: \/data/d' \
    "kubernetes.client.V1Job refuses it: 1 validation error for V1VolumeMount"

echo "== 2. the pods' commands with JOB_COMPLETION_INDEX"
export PATH="$(dirname "$strata"):$PATH"
cp "$root/scenes/mirrors.toml" "$work/scene.toml"
"$strata" render "$work/scene.toml" --backend cpu -o "$work/whole.pfm" 2>/dev/null
"$py" "$root/ci/k8s-check.py" run "$manifest" --dir "$work" --env BACKEND=cpu
cmp "$work/whole.pfm" "$work/out.pfm" || fail "the assembled tiles differ from the one-process render"
[ -s "$work/out.png" ] || fail "no out.png"
echo "SAME: the Indexed Job's 8 pods' tiles assembled = the one-process render"
echo "ci/k8s-check.sh: all checks passed"
