#!/bin/bash
# Tiles of one image as a Slurm job array: task T renders tiles T*PER .. T*PER+PER-1 of
# TILES in one process, so the process and backend start are paid once per task.
#SBATCH --job-name=strata-tiles
#SBATCH --array=0-7
#SBATCH --requeue
set -euo pipefail
scene=${SCENE:-scene.toml} backend=${BACKEND:-cuda} tiles=${TILES:-64} per=${PER:-8}
first=$((SLURM_ARRAY_TASK_ID * per))
mkdir -p tiles
exec strata render "$scene" --backend "$backend" \
    --tile "$first..$((first + per - 1))/$tiles" -o tiles/t%04d.pfm
