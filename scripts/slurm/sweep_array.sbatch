#!/usr/bin/env bash
# One array task of a sharded sweep: task K of an array 1-M runs `ocplab sweep --shard K/M`
# into OUT/shard_K.  Submitted by scripts/slurm/submit.sh (which sets the array, the
# resources and OCPLAB_BIN); by hand:
#   sbatch --array=1-M scripts/slurm/sweep_array.sbatch OUT M SCENARIO --set KEY=V1,V2 ...
# Default resources (submit.sh's command line overrides them; docs/scaling.md sizes them):
#SBATCH --job-name=ocplab-sweep
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=01:00:00
set -euo pipefail
out="$1" shards="$2" scenario="$3"
shift 3
k="${SLURM_ARRAY_TASK_ID:?not an array task (submit with --array=1-M)}"
# --jobs: the points of this shard run in parallel on the CPUs Slurm gave the task.
cmd=("${OCPLAB_BIN:-ocplab}" sweep "$scenario" "$@" --shard "$k/$shards" --jobs "${SLURM_CPUS_PER_TASK:-1}"
  --plan-cache "$out/plan_cache" --out "$out/shard_$k")
echo "task $k/$shards of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname): ${cmd[*]}"
exec "${cmd[@]}"
