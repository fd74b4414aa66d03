#!/usr/bin/env bash
# Submits a sharded sweep or Monte Carlo campaign to Slurm: a job array of M tasks (task K
# runs --shard K/M into OUT/shard_K) and a merge job that starts when every task succeeded
# (--dependency=afterok) and writes OUT/merged.  OUT must be on a file system every node
# sees (the shards, their logs in OUT/logs and the shared plan cache OUT/plan_cache).
#
#   scripts/slurm/submit.sh sweep      SCENARIO OUT M --set KEY=V1,V2 [--set ...]
#   scripts/slurm/submit.sh montecarlo SCENARIO OUT M [--runs N] [--seed S] [--fault-probability P] ...
#
# Prints "array <id>" and "merge <id>" (then `scontrol show job <id>` or squeue follow them).
# Environment (docs/scaling.md says how to size the resources):
#   OCPLAB_BIN        the ocplab binary (default: build/bin/ocplab of this checkout, else ocplab on PATH)
#   OCPLAB_CPUS       --cpus-per-task of an array task, also its --jobs (default 2)
#   OCPLAB_MEM        --mem of an array task (default 2G)
#   OCPLAB_TIME       --time of an array task (default 01:00:00)
#   OCPLAB_PARTITION  --partition (default: the cluster's default partition)
#   OCPLAB_SBATCH     extra sbatch options for both jobs (e.g. "--account=abc --qos=short")
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
usage() {
  sed -n '7,9p' "${BASH_SOURCE[0]}" | sed 's/^# *//' >&2
  exit 2
}
[ $# -ge 4 ] || usage
kind="$1" scenario="$2" out="$3" shards="$4"
shift 4
case "$kind" in
  sweep | montecarlo) ;;
  *) echo "submit.sh: error: kind: '$kind' is neither sweep nor montecarlo" >&2; exit 2 ;;
esac
if ! [[ "$shards" =~ ^[0-9]+$ ]] || [ "$shards" -lt 1 ]; then
  echo "submit.sh: error: M: '$shards' is not a shard count >= 1" >&2
  exit 2
fi
bin="${OCPLAB_BIN:-}"
if [ -z "$bin" ]; then
  if [ -x "$root/build/bin/ocplab" ]; then bin="$root/build/bin/ocplab"; else bin="$(command -v ocplab || true)"; fi
fi
[ -n "$bin" ] && [ -x "$bin" ] || { echo "submit.sh: error: OCPLAB_BIN: no ocplab binary (build it: scripts/build.sh)" >&2; exit 2; }
bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")"
# A scenario file becomes an absolute path (the jobs run elsewhere); a shipped name stays.
[ -f "$scenario" ] && scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"
mkdir -p "$out/logs"
out="$(cd "$out" && pwd)"
common=(--parsable --chdir="$out" ${OCPLAB_PARTITION:+--partition="$OCPLAB_PARTITION"} ${OCPLAB_SBATCH:-})
export OCPLAB_BIN="$bin"  # sbatch's default --export=ALL hands it to the jobs
array=$(sbatch "${common[@]}" --array="1-$shards" --cpus-per-task="${OCPLAB_CPUS:-2}" --mem="${OCPLAB_MEM:-2G}" \
  --time="${OCPLAB_TIME:-01:00:00}" --output="$out/logs/${kind}_%A_%a.out" \
  "$here/${kind}_array.sbatch" "$out" "$shards" "$scenario" "$@")
array="${array%%;*}"  # --parsable: "id" or "id;cluster"
merge=$(sbatch "${common[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$out/logs/${kind}_merge_%j.out" "$here/${kind}_merge.sbatch" "$out" "$shards")
merge="${merge%%;*}"
echo "array $array"
echo "merge $merge"
