#!/usr/bin/env bash
# A sweep spread over a Slurm job array: every task runs its share of the runs into the shared
# --out, each run on one core; the report job runs once every task has finished.
#
#   sbatch --array=0-15 docs/sweep-job-array.sh all /shared/repro
#   sbatch --dependency=afterok:<array job id> --wrap "coreshell-view sweep all --out /shared/repro \
#       && coreshell-view report --from /shared/repro"
#
# A preempted or failed task is simply submitted again: runs already stored are skipped.
#SBATCH --job-name=coreshell-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
set -euo pipefail
SERIES="${1:?series: rst, edl, gap, all or a sweep file}"
OUT="${2:?the shared output directory}"
coreshell-view sweep "$SERIES" --out "$OUT" --seeds "${SEEDS:-5}" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet \
    --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}"
