#!/usr/bin/env bash
# Submits a sweep as a job array and its merge as a dependent job:
#   examples/slurm/submit.sh PLAN.toml OUT [SHARDS]
# Extra sbatch options (e.g. --partition=gpu) go in SBATCH_PARTITION etc.,
# which sbatch reads from the environment.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
plan=${1:?usage: submit.sh PLAN.toml OUT [SHARDS]}
out=${2:?usage: submit.sh PLAN.toml OUT [SHARDS]}
shards=${3:-4}
array=$(sbatch --parsable --array="0-$((shards - 1))" "$here/sweep.sbatch" "$plan" "$out")
merge=$(sbatch --parsable --dependency="afterok:${array%%;*}" "$here/merge.sbatch" "$out")
echo "submitted the sweep as job array ${array%%;*} ($shards shards) and its merge as job ${merge%%;*}"
echo "results: $out/merged/table.md once job ${merge%%;*} is done (squeue -j ${merge%%;*})"
