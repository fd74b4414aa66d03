#!/usr/bin/env bash
# One array task of a sharded Monte Carlo campaign: task K of an array 1-M runs
# `ocplab montecarlo --shard K/M` into OUT/shard_K (run i draws from (seed, i), so the
# shards together are the unsharded campaign).  Submitted by scripts/slurm/submit.sh; by hand:
#   sbatch --array=1-M scripts/slurm/montecarlo_array.sbatch OUT M SCENARIO --runs N --seed S ...
# Default resources (submit.sh's command line overrides them; docs/scaling.md sizes them):
#SBATCH --job-name=ocplab-montecarlo
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=02:00:00
set -euo pipefail
out="$1" shards="$2" scenario="$3"
shift 3
k="${SLURM_ARRAY_TASK_ID:?not an array task (submit with --array=1-M)}"
cmd=("${OCPLAB_BIN:-ocplab}" montecarlo "$scenario" "$@" --shard "$k/$shards" --jobs "${SLURM_CPUS_PER_TASK:-1}"
  --plan-cache "$out/plan_cache" --out "$out/shard_$k")
echo "task $k/$shards of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname): ${cmd[*]}"
exec "${cmd[@]}"
