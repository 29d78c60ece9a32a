#!/bin/bash
# Frames of the scene's camera path as a Slurm job array: task T renders frames
# T*PER .. T*PER+PER-1 in one process (one render session, the camera updated in place).
#SBATCH --job-name=strata-frames
#SBATCH --array=0-4
#SBATCH --requeue
set -euo pipefail
scene=${SCENE:-scene.toml} backend=${BACKEND:-cuda} per=${PER:-1}
first=$((SLURM_ARRAY_TASK_ID * per))
mkdir -p frames
exec strata render "$scene" --backend "$backend" \
    --frames "$first..$((first + per - 1))" -o frames/f_%04d.png
