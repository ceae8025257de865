#!/bin/bash
# One shard of a Monte Carlo scenario per task of a Slurm job array; the merge
# runs as a job that depends on the whole array (mc_merge.sbatch). From the
# repository root, on a filesystem every node sees:
#
#   N=16
#   jid=$(sbatch --parsable --array=1-$N scripts/slurm/mc_shard.sbatch scenarios/fixed_scheduling_mc.toml mc_work $N)
#   sbatch --dependency=afterok:$jid scripts/slurm/mc_merge.sbatch mc_work mc $N
#
# Arguments: SCENARIO WORK N. Task K writes WORK/shard_K_of_N; HARNESS names the
# binary (default target/release/harness).
#SBATCH --job-name=mc-shard
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
scenario=$1 work=$2 n=$3
k=${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=1-N}
mkdir -p "$work"
HARNESS_PROGRESS=off exec "${HARNESS:-target/release/harness}" run "$scenario" \
    --shard "$k/$n" --out "$work/shard_${k}_of_${n}" --threads "${SLURM_CPUS_PER_TASK:-1}"
