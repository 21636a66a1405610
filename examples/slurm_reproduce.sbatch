#!/bin/bash
# SLURM: the paper preset of granfluct over the cores of a cluster allocation.
# Every run is an independent system; mpi4py rank r of the sweep takes runs r, r+P, ...
# (DSMC runs and the MD runs of the preset are single-rank).  Finished runs are reused and
# interrupted ones resume from their restart files: resubmitting after a time-out continues.
#SBATCH --job-name=granfluct-paper
#SBATCH --ntasks=32
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=granfluct-paper-%j.log
set -euo pipefail
cd "$SLURM_SUBMIT_DIR"          # the repository, after `make setup` on a login node
export LD_LIBRARY_PATH="$PWD/.venv/lib:${LD_LIBRARY_PATH:-}"
export OMP_NUM_THREADS=1
srun --mpi=pmi2 .venv/bin/granfluct reproduce --preset paper --out results/paper
# or, with the venv's MPICH instead of srun:
#   .venv/bin/mpirun -np "$SLURM_NTASKS" .venv/bin/granfluct reproduce --preset paper --out results/paper
