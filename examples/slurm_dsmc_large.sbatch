#!/bin/bash
# SLURM: one large vibrated-gas DSMC system (N = 1e5, square box, rho = 0.04, alpha = 0.99)
# on many ranks: fix dsmc's grid of cells cut along y among the ranks (processors 1 P 1),
# the same numbers bit for bit on any P.  `granfluct run` itself runs once, on the first
# node; it starts the venv's mpirun (MPICH hydra), which launches the P LAMMPS ranks through
# SLURM's allocation.  Killed by the time limit, the run resumes from its restart file when
# the job is resubmitted, on any rank count that divides NY.
#
# P must divide the grid's NY (the cells along y; granfluct rounds NY down to a multiple of
# 16, so 1-16 ranks always fit).  For N = 1e5 the default cells of one mean free path give
# NX x NY = 179 x 176 (176 = 16 x 11: P = 16, 22, 44 or 88); --cell-size 0.93 gives NY = 192,
# which 64 ranks divide (three columns of cells per rank).  Memory: 160-210 bytes per atom
# (LAMMPS and fix dsmc, docs/validation/performance.md §3c), so any node will do; the limit
# is communication: with three columns per rank, atoms cross between ranks at every step.
#SBATCH --job-name=granfluct-dsmc-1e5
#SBATCH --ntasks=64
#SBATCH --cpus-per-task=1
#SBATCH --time=12:00:00
#SBATCH --output=granfluct-dsmc-1e5-%j.log
set -euo pipefail
cd "$SLURM_SUBMIT_DIR"          # the repository, after `make setup` on a login node
export LD_LIBRARY_PATH="$PWD/.venv/lib:${LD_LIBRARY_PATH:-}"
export OMP_NUM_THREADS=1
# H = L = sqrt(N / rho) = 1581.14 (the square scan's box); production in collisions per
# particle at the mean density (see `granfluct run dsmc-vibrated --help`)
.venv/bin/granfluct run dsmc-vibrated --N 100000 --H 1581.1388300841897 --density 0.04 \
    --alpha 0.99 --wall thermal --T0 1 --seed 1 --cell-shape grid --cell-size 0.93 \
    --production 400000 --sample-every 10 --dump-every 400 \
    --np "$SLURM_NTASKS" --out results/dsmc_N100000
