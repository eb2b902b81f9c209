#!/usr/bin/env bash
# Analyse a corpus on a Slurm cluster as an array job: task K of N takes the
# K-th share of the expanded input list (padface analyze --shard K/N: input i,
# counted from 1 in sorted order, goes to shard ((i - 1) mod N) + 1), so the
# N tasks together cover every input exactly once and a re-submitted task
# resumes (finished inputs are skipped by their .done records).
#
#   sbatch --array=1-16 docs/slurm-array.sh /shared/corpus/videos /shared/out
#
#SBATCH --job-name=padface
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --output=padface-%A_%a.log
set -euo pipefail
inputs="${1:?usage: sbatch --array=1-N docs/slurm-array.sh INPUT_DIR OUT_DIR}"
out="${2:?usage: sbatch --array=1-N docs/slurm-array.sh INPUT_DIR OUT_DIR}"
k="${SLURM_ARRAY_TASK_ID:?run me with sbatch --array}"
n="${SLURM_ARRAY_TASK_COUNT:?run me with sbatch --array}"
# Each task its own output folder: analyze takes an advisory lock on it.
exec padface analyze "$inputs" -o "$out/shard-$k" --shard "$k/$n" -j "${SLURM_CPUS_PER_TASK:-1}"
