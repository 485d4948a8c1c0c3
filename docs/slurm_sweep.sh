#!/bin/bash
# A (chi_e, eta) DEM sweep as a Slurm job array: task i runs shard i of N,
# each task on NTASKS MPI ranks; a dependent job merges the map.
#
#   sbatch --array=0-15 docs/slurm_sweep.sh sweep_paper.toml out/sweep_paper
#   sbatch --dependency=afterany:<array job id> --wrap \
#     "selfcharge sweep dem --config sweep_paper.toml --out out/sweep_paper --merge-only"
#
# A task killed by its time limit is resubmitted as it is (sbatch --array=<i>):
# finished points are skipped and DEM points continue from their checkpoints.
#SBATCH --job-name=selfcharge-sweep
#SBATCH --ntasks=4              # MPI ranks per shard
#SBATCH --cpus-per-task=1       # OpenMP threads per point (results do not depend on it)
#SBATCH --time=24:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
CONFIG=${1:?sweep config}
OUT=${2:?output directory}
SHARDS=${SLURM_ARRAY_TASK_COUNT:?run as a job array}
srun --mpi=pmix selfcharge -q sweep dem --config "$CONFIG" --out "$OUT" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --threads "${SLURM_CPUS_PER_TASK:-1}"
