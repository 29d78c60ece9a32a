# Sourced by the GPU machine's scripts (gpu-check.sh, gpu-bench.sh): the step log and
# summary, and wgpu's Vulkan loader. The sourcing script sets `logs` (an absolute
# LOGDIR), `here` and `root` (where .gl/ may be) and `strata` first.

summary="$logs/summary.txt"
: >"$summary"
status=0
# STEP_BUDGET_S: the seconds every `step` together may take from here (0: no bound); a
# step is killed when they run out, and later ones are noted SKIPPED.
step_budget="${STEP_BUDGET_S:-0}"
step_start=$SECONDS
note() { echo "$*" | tee -a "$summary"; }
skipped() { note "SKIPPED $1: $2"; status=1; }
# step NAME CMD...: runs CMD with its output in LOGDIR/NAME.log, notes PASS or FAIL.
step() {
  local name="$1"; shift
  if [ "$step_budget" -gt 0 ]; then
    local left=$((step_budget - (SECONDS - step_start)))
    if [ "$left" -le 0 ]; then skipped "$name" "over the ${step_budget} s budget"; return 1; fi
    set -- timeout "$left" "$@"
  fi
  echo "== $name: $*" | tee -a "$logs/$name.log"
  local t0=$SECONDS
  "$@" >>"$logs/$name.log" 2>&1
  local rc=$?
  if [ $rc -eq 0 ]; then note "PASS    $name ($((SECONDS - t0)) s)"; else note "FAIL    $name (exit $rc, $((SECONDS - t0)) s): see $name.log"; status=1; fi
  return $rc
}

# vulkan_loader: unpacks the loader packages carried in .gl/ (the GPU machine has none)
# and points the loader at the NVIDIA driver's ICD where it does not find it by itself.
vulkan_loader() {
  local gl f
  for gl in "$here/.gl" "$root/.gl"; do
    [ -d "$gl" ] && for f in "$gl"/*.deb; do dpkg -x "$f" /; done
  done
  ldconfig 2>/dev/null || true
  if ! "$strata" devices 2>/dev/null | grep -qE 'DiscreteGpu|IntegratedGpu'; then
    export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  fi
}
