tiles_job=$(sbatch --parsable tiles.sbatch)
assemble_job=$(sbatch --parsable --dependency=afterok:"$tiles_job" assemble.sbatch)
