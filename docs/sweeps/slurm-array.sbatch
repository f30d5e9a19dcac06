#!/bin/bash
# One Slurm array task per shard of a sweep plan: `sumo-gail sweep` reads
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT and runs its shard (the same
# split as --shard I/N), writing OUT/results-shard-I-of-N.jsonl. A task that is
# preempted or times out is resubmitted as is: --resume skips the cells it had
# finished. Then, on the login node:
#   sumo-gail sweep merge --out OUT/results.jsonl OUT/results-shard-*-of-16.jsonl
#   sumo-gail sweep report OUT/results.jsonl
#SBATCH --job-name=sumo-gail-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
PLAN=${PLAN:-configs/sweeps/us101-share-demand.toml}
OUT=${OUT:-out/sweeps/$(basename "$PLAN" .toml)}
# each cell is one SUMO in its own process: one job per core the task holds
RESUME=$([ -f "$OUT/results-shard-${SLURM_ARRAY_TASK_ID}-of-${SLURM_ARRAY_TASK_COUNT}.jsonl" ] && echo --resume || true)
srun sumo-gail sweep "$PLAN" --out "$OUT" --jobs "$SLURM_CPUS_PER_TASK" --quiet $RESUME
