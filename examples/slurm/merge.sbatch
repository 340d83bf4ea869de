#!/usr/bin/env bash
# Merges the shard folders OUT/shard-* of a sweep job array into
# OUT/merged: exactly the files an unsharded sweep writes. Submit it to
# run after the array (examples/slurm/submit.sh does):
#
#   sbatch --dependency=afterok:JOBID examples/slurm/merge.sbatch OUT
#SBATCH --job-name=flockform-merge
#SBATCH --partition=main
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=flockform-merge-%j.out
set -euo pipefail
out=${1:?usage: sbatch merge.sbatch OUT}
flockform=${FLOCKFORM:-flockform}
exec "$flockform" sweep merge "$out"/shard-* --out "$out/merged"
