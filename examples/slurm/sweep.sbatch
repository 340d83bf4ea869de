#!/usr/bin/env bash
# A flockform sweep as a Slurm job array: array task K runs shard K of N
# (`--shard slurm` reads SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT)
# into OUT/shard-K. Submit it as it is, changing only the partition:
#
#   sbatch examples/slurm/sweep.sbatch PLAN.toml OUT
#   sbatch --array=0-15 examples/slurm/sweep.sbatch PLAN.toml OUT   # 16 shards
#
# then merge with the dependent job (examples/slurm/submit.sh does both):
#
#   sbatch --dependency=afterok:JOBID examples/slurm/merge.sbatch OUT
#
# A shard that fails or is cancelled can be submitted again alone
# (`sbatch --array=K ...`): it resumes and runs only what it lacks.
# The flockform binary is found on PATH, or set FLOCKFORM=/path/to/flockform.
#SBATCH --job-name=flockform-sweep
#SBATCH --partition=main
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=flockform-sweep-%A_%a.out
set -euo pipefail
plan=${1:?usage: sbatch sweep.sbatch PLAN.toml OUT}
out=${2:?usage: sbatch sweep.sbatch PLAN.toml OUT}
flockform=${FLOCKFORM:-flockform}
exec "$flockform" sweep "$plan" --shard slurm \
  --out "$out/shard-${SLURM_ARRAY_TASK_ID:?not in a Slurm job array}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}"
