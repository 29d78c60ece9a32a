#!/usr/bin/env bash
# docs/jobs.md's Slurm jobs on a real one-node Slurm (Debian's slurm-wlm and munge, as
# root), run as the docs show them: ci/jobs/tiles.sbatch, assemble.sbatch (submitted by
# ci/jobs/submit-tiles.sh) and frames.sbatch, on the CPU backend. Checks:
#   1. tiles (one task requeued while it runs) assembled by the afterok job: the one-process
#      render bit for bit, and the requeued task ran again (Restarts=1);
#   2. frames: each the one-process render of that frame, bit for bit;
#   3. a task cancelled mid-render (scancel of one index) leaves no temporary file and no
#      set that assemble accepts; resubmitting that index alone completes the image;
#   4. tasks that fail (a scene that does not exist; --backend cuda on this GPU-less node)
#      exit non-zero with a clear message, and the afterok assemble job never runs.
# The daemons this script starts are stopped by their pids on any exit.
#
#   bash ci/slurm.sh [STRATA]      (STRATA: the binary; target/release/strata by default)
#
# Exit 0: every check passed; 1: a check failed; 3: skipped (not root, or no apt-get),
# with a "SKIPPED ... (not a pass)" line.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
strata="$(realpath "${1:-$root/target/release/strata}")"
timeout_s="${SLURM_TIMEOUT_S:-120}"   # the most any one wait below may take

if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
    echo "SKIPPED: ci/slurm.sh needs root and apt-get to start a Slurm (not a pass)"
    exit 3
fi
[ -x "$strata" ] || { echo "ci/slurm.sh: no strata binary at $strata (cargo build --release)" >&2; exit 1; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null)
fi

host="$(hostname -s)"
work="$(mktemp -d /tmp/strata-slurm.XXXXXX)"
spool="$work/spool"
mkdir -p "$spool/ctld" "$spool/d" "$work/logs"
pids=()
stop() {
    local rc=$?
    scancel --user=root >/dev/null 2>&1 || true
    # slurmd, slurmctld, then munged: the reverse of their start.
    local i
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill "${pids[i]}" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "${pids[i]}" 2>/dev/null || break; sleep 0.1; done
        kill -9 "${pids[i]}" 2>/dev/null || true
    done
    [ -f /etc/slurm/slurm.conf.strata ] && rm -f /etc/slurm/slurm.conf /etc/slurm/slurm.conf.strata
    if [ "$rc" != 0 ]; then
        echo "ci/slurm.sh: FAILED (exit $rc); daemon logs:" >&2
        tail -n 20 "$work"/logs/*.log >&2 2>/dev/null || true
    fi
    rm -rf "$work"
    exit "$rc"
}
trap stop EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }
# pid_of FILE: the pid a daemon wrote, waiting for the file a little.
pid_of() {
    for _ in $(seq 100); do [ -s "$1" ] && { cat "$1"; return; }; sleep 0.1; done
    fail "no pid file $1"
}

echo "== munge"
if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge
chown munge:munge /run/munge
if [ -S /run/munge/munge.socket.2 ] && munge -n </dev/null >/dev/null 2>&1; then
    echo "munged already runs here; using it"
else
    munged --force --pid-file="$work/munged.pid" --log-file="$work/logs/munged.log"
    pids+=("$(pid_of "$work/munged.pid")")
fi

echo "== slurm.conf"
[ -e /etc/slurm/slurm.conf ] && fail "/etc/slurm/slurm.conf exists: this script writes its own and will not replace one"
mem_mb=$(($(awk '/^MemTotal/ {print $2}' /proc/meminfo) / 1024 * 9 / 10))
mkdir -p /etc/slurm
cat >/etc/slurm/slurm.conf <<EOF
# written by strata's ci/slurm.sh; removed when it exits
ClusterName=strata-ci
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$spool/ctld
SlurmdSpoolDir=$spool/d
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/logs/slurmctld.log
SlurmdLogFile=$work/logs/slurmd.log
NodeName=$host CPUs=$(nproc) RealMemory=$mem_mb State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
touch /etc/slurm/slurm.conf.strata

echo "== slurmctld, slurmd"
slurmctld -c
pids+=("$(pid_of "$work/slurmctld.pid")")
slurmd -c
pids+=("$(pid_of "$work/slurmd.pid")")
t0=$SECONDS
until sinfo -h -o %T 2>/dev/null | grep -qx idle; do
    [ $((SECONDS - t0)) -lt 60 ] || fail "the node is not idle after 60 s: $(sinfo 2>&1)"
    sleep 1
done
echo "node $host idle after $((SECONDS - t0)) s"

# wait_done JOB...: until no task of the jobs is pending or running (bounded).
wait_done() {
    local t0=$SECONDS
    while [ -n "$(squeue -h -j "$(IFS=,; echo "$*")" -t PD,R,CG,CF,RQ,S 2>/dev/null)" ]; do
        [ $((SECONDS - t0)) -lt "$timeout_s" ] || fail "jobs $* not done after $timeout_s s: $(squeue)"
        sleep 1
    done
}
# state JOB: each task's JobState and ExitCode, one line each ("COMPLETED 0:0").
state() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]* .*ExitCode=[0-9:]*' | sed 's/JobState=\([A-Z_]*\).*ExitCode=/\1 /'; }
# only_state JOB WANT: every task of JOB ended in WANT.
only_state() {
    local got; got="$(state "$1" | awk '{print $1}' | sort -u)"
    [ "$got" = "$2" ] || fail "job $1: task states $(echo $got), expected $2; $(scontrol -o show job "$1")"
}
# reason JOB: why a pending job waits.
reason() { squeue -h -j "$1" -o %r; }

# The scenes: paper51 at 1280x960 for the tiles (a tile long enough to cancel a task
# between two of its tiles), mirrors at 320x240 with a camera path for the frames.
export PATH="$(dirname "$strata"):$PATH" BACKEND=cpu
scene_of() { sed -e "s/^width = .*/width = $2/" -e "s/^height = .*/height = $3/" "$root/scenes/$1.toml"; }
# run_dir NAME SCENE W H: a fresh folder with the job files and SCENE at WxH as scene.toml.
run_dir() {
    local d="$work/$1"; mkdir -p "$d"
    cp "$root"/ci/jobs/*.sbatch "$root"/ci/jobs/submit-tiles.sh "$d/"
    scene_of "$2" "$3" "$4" >"$d/scene.toml"
    echo "$d"
}
scene_of paper51 1280 960 >"$work/tiles.toml"
strata render "$work/tiles.toml" --backend cpu -o "$work/whole.pfm" 2>/dev/null

echo "== 1. tiles, one task requeued while it runs, then assembled"
d="$(run_dir tiles paper51 1280 960)"; cd "$d"
. ./submit-tiles.sh
t0=$SECONDS
until [ "$(squeue -h -j "${tiles_job}_3" -o %T 2>/dev/null)" = RUNNING ]; do
    [ $((SECONDS - t0)) -lt "$timeout_s" ] || fail "task 3 never ran"
    sleep 0.2
done
scontrol requeue "${tiles_job}_3"
# Slurm holds a requeued job for about two minutes before it may start again; once it is
# pending for that, an admin's StartTime=now ends the wait (the restart is the same).
t0=$SECONDS
until [ "$(reason "${tiles_job}_3")" = BeginTime ]; do
    [ $((SECONDS - t0)) -lt "$timeout_s" ] || fail "task 3 not pending after its requeue"
    sleep 0.2
done
scontrol update JobId="${tiles_job}_3" StartTime=now
wait_done "$tiles_job" "$assemble_job"
only_state "$tiles_job" COMPLETED
only_state "$assemble_job" COMPLETED
restarts=$(scontrol -o show job "${tiles_job}_3" | grep -o 'Restarts=[0-9]*')
[ "$restarts" = Restarts=1 ] || fail "the requeued task 3: $restarts, expected Restarts=1"
cmp "$work/whole.pfm" out.pfm || fail "the assembled tiles differ from the one-process render"
[ -s out.png ] || fail "no out.png"
[ -z "$(find . -name '.strata-*')" ] || fail "temporary files left: $(find . -name '.strata-*')"
echo "SAME: 8 tasks x 8 tiles (task 3 requeued and rerun) assembled = the one-process render"

echo "== 2. frames"
d="$(run_dir frames mirrors 320 240)"; cd "$d"
printf '\n[[camera.key]]\nframe = 0\nposition = [0.0, 1.5, -7.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[camera.key]]\nframe = 4\nposition = [4.0, 1.5, -3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y_deg = 53.0\n' >>scene.toml
strata render scene.toml --backend cpu --frames 0..4 -o one_%04d.png 2>/dev/null
frames_job=$(sbatch --parsable frames.sbatch)
wait_done "$frames_job"
only_state "$frames_job" COMPLETED
for f in 0 1 2 3 4; do
    n=$(printf %04d $f)
    cmp "one_$n.png" "frames/f_$n.png" || fail "frame $f of the array differs from the one-process frame"
done
echo "SAME: 5 frame tasks = the one-process frames"

echo "== 3. a task cancelled mid-render, then resubmitted alone"
# 16 tiles, 2 a task (the file's TILES and PER): task 5 renders tiles 10 and 11. The image
# is large enough that a tile takes about a second: the cancel must land while tile 11
# renders, after tile 10 is written.
scene_of paper51 3840 2880 >"$work/cancel.toml"
strata render "$work/cancel.toml" --backend cpu -o "$work/cancel-whole.pfm" 2>/dev/null
d="$(run_dir cancel paper51 3840 2880)"; cd "$d"
export TILES=16 PER=2
job=$(sbatch --parsable tiles.sbatch)
log="slurm-${job}_5.out"
t0=$SECONDS
# Task 5 has written its first tile and renders its second.
until [ -f "$log" ] && grep -q 'tile 10/16' "$log"; do
    [ $((SECONDS - t0)) -lt "$timeout_s" ] || fail "task 5 never wrote its first tile"
    sleep 0.05
done
scancel "${job}_5"
wait_done "$job"
[ "$(state "${job}_5" | awk '{print $1}')" = CANCELLED ] || fail "task 5: $(state "${job}_5")"
[ ! -e tiles/t0011.pfm ] || fail "task 5 wrote its second tile before the cancel arrived: nothing was tested"
[ -z "$(find . -name '.strata-*')" ] || fail "the cancelled task left temporary files: $(find . -name '.strata-*')"
# Every tile that is there is whole (assemble checks each against its sidecar): the set is
# refused for the one missing.
if strata assemble tiles/t*.pfm -o out.pfm 2>err.txt; then fail "assemble accepted the set"; fi
grep -q "tile 11 of 16 missing (have 15 of 16)" err.txt || fail "assemble: $(cat err.txt)"
[ ! -e out.pfm ] || fail "assemble wrote out.pfm"
echo "task 5 cancelled while it rendered tile 11: $(cat err.txt)"
again=$(sbatch --parsable --array=5 tiles.sbatch)
wait_done "$again"
only_state "$again" COMPLETED
strata assemble tiles/t*.pfm -o out.pfm
cmp "$work/cancel-whole.pfm" out.pfm || fail "after resubmitting task 5 the image differs"
echo "SAME: task 5 resubmitted alone completes the one-process image"
unset TILES PER

echo "== 4. failing tasks; the afterok assemble never runs"
for case in missing-scene cuda; do
    d="$(run_dir "$case" mirrors 160 120)"; cd "$d"
    case $case in
        missing-scene) export SCENE=no-such-scene.toml; expect="cannot read no-such-scene.toml" ;;
        cuda) export BACKEND=cuda; expect="cuda: " ;;
    esac
    . ./submit-tiles.sh
    wait_done "$tiles_job"
    only_state "$tiles_job" FAILED
    if state "$tiles_job" | grep -q ' 0:0$'; then fail "a failed task exited 0"; fi
    grep -q "strata: error:.*$expect" "slurm-${tiles_job}_0.out" ||
        fail "$case: task 0's log has no clear error: $(cat "slurm-${tiles_job}_0.out")"
    # Slurm keeps a job whose afterok can never hold pending, with this reason.
    t0=$SECONDS
    until [ "$(reason "$assemble_job")" = DependencyNeverSatisfied ]; do
        [ $((SECONDS - t0)) -lt "$timeout_s" ] || fail "assemble job: $(scontrol -o show job "$assemble_job")"
        sleep 0.5
    done
    scancel "$assemble_job"
    [ ! -e out.png ] && [ ! -e out.pfm ] || fail "$case: the assemble job ran"
    echo "$case: tasks FAILED ($(grep -h -o 'strata: error:.*' "slurm-${tiles_job}_0.out" | head -1)); assemble not run"
    unset SCENE; export BACKEND=cpu
done
cd "$root"
echo "ci/slurm.sh: all checks passed"
