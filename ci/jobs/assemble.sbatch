#!/bin/bash
# Joins the tiles of tiles.sbatch once every task of it succeeded (submit-tiles.sh).
#SBATCH --job-name=strata-assemble
set -euo pipefail
exec strata assemble tiles/t*.pfm -o out.png --float-out out.pfm
