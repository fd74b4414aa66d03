#!/usr/bin/env bash
# The merge job of a sharded campaign: `ocplab montecarlo-merge OUT/shard_1 ... OUT/shard_M
# --out OUT/merged`, submitted with --dependency=afterok:<array job> by scripts/slurm/submit.sh.
# It fails (exit 2) for a missing or repeated run or a shard of another campaign, naming them.
#SBATCH --job-name=ocplab-montecarlo-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
set -euo pipefail
out="$1" shards="$2"
dirs=()
for ((k = 1; k <= shards; ++k)); do dirs+=("$out/shard_$k"); done
exec "${OCPLAB_BIN:-ocplab}" montecarlo-merge "${dirs[@]}" --out "$out/merged"
