#!/usr/bin/env bash
# A proof split into N shards as a Slurm job array, then a dependent merge-and-audit job.
#
#   sbatch --array=1-16 scripts/shards/slurm.sbatch certificates/m.onnx car.toml /shared/run1
#   sbatch --dependency=afterany:<array job id> --wrap \
#     "clfcert merge /shared/run1/part*.json -o /shared/run1/m.cert.json && \
#      clfcert audit /shared/run1/m.cert.json --model certificates/m.onnx --vehicle car.toml --with-z3"
#
# Each task proves part $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT on the cores Slurm
# gives it; the directory must be shared by the nodes. A task's exit status is certify's
# (0 certified part, 1 refuted, 2 inconclusive): the merge runs afterany and decides.
#SBATCH --job-name=clfcert-shard
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
model=$1 vehicle=$2 dir=$3
mkdir -p "$dir"
exec clfcert certify "$model" --vehicle "$vehicle" -q \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --certificate "$dir/part${SLURM_ARRAY_TASK_ID}.json"
