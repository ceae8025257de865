#!/bin/bash
# Merges the N shard folders that mc_shard.sbatch wrote into OUT (see there).
# Arguments: WORK OUT N.
#SBATCH --job-name=mc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=slurm-%j-merge.out
set -euo pipefail
work=$1 out=$2 n=$3
shards=()
for k in $(seq 1 "$n"); do shards+=("$work/shard_${k}_of_${n}"); done
exec "${HARNESS:-target/release/harness}" merge --out "$out" "${shards[@]}"
