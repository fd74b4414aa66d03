#!/usr/bin/env bash
# Flies the online-planning and moving-obstacle experiments of docs/experiments.md
# ("Planning in flight") with `ocplab run`, keeps each run's summary.json under
# docs/data/online/<run>/ and rewrites that section's table from them
# (reports/online_table.py).  The full runs (steps.csv, predictions.csv, figures by
# `ocplab report <dir>`) go to results/online/<run>/.  Builds first if needed.
#   scripts/online_experiments.sh [--no-update]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
[ -x "$build/bin/ocplab" ] || bash "$root/scripts/build.sh"
out="$root/results/online"
data="$root/docs/data/online"
variants="$out/scenarios"
mkdir -p "$out" "$data" "$variants"
scenarios="$root/problems/freeflyer/scenarios"
# The variants: the same files with one setting changed (written here, not shipped).
sed 's/^planner:$/planner:/; s/^  backend: ipopt$/  backend: altro/' "$scenarios/obstacle.yaml" \
  | sed 's/^name: obstacle$/name: obstacle_altro_offline/' > "$variants/obstacle_altro_offline.yaml"
sed 's/^name: crossing_obstacle$/name: crossing_no_replanning/; s/min_horizon_s: 10}/min_horizon_s: 10, replan: false}/' \
  "$scenarios/crossing_obstacle.yaml" > "$variants/crossing_no_replanning.yaml"
sed 's/^name: crossing_obstacle$/name: crossing_thesis_nmpc_no_replanning/; s/min_horizon_s: 10}/min_horizon_s: 10, replan: false}/; s/^  obstacles: true$/  obstacles: false/' \
  "$scenarios/crossing_obstacle.yaml" > "$variants/crossing_thesis_nmpc_no_replanning.yaml"
sed 's/^name: crossing_obstacle$/name: crossing_thesis_nmpc/; s/^  obstacles: true$/  obstacles: false/' \
  "$scenarios/crossing_obstacle.yaml" > "$variants/crossing_thesis_nmpc.yaml"
sed 's/^name: crossing_obstacle$/name: crossing_thesis_nmpc_predicted/; s/min_horizon_s: 10}/min_horizon_s: 10, obstacles: predicted}/; s/^  obstacles: true$/  obstacles: false/' \
  "$scenarios/crossing_obstacle.yaml" > "$variants/crossing_thesis_nmpc_predicted.yaml"
status=0
for run in online_obstacle "$variants/obstacle_altro_offline.yaml" appearing_obstacle crossing_obstacle \
           "$variants/crossing_no_replanning.yaml" "$variants/crossing_thesis_nmpc_no_replanning.yaml" \
           "$variants/crossing_thesis_nmpc.yaml" \
           "$variants/crossing_thesis_nmpc_predicted.yaml"; do
  name="$(basename "$run" .yaml)"
  echo "online_experiments.sh: $name"
  "$build/bin/ocplab" run "$run" --out "$out/$name" --no-cache || status=1
  mkdir -p "$data/$name"
  cp "$out/$name/summary.json" "$data/$name/summary.json"
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if [ "${1:-}" = "--no-update" ]; then
  "$python" "$root/reports/online_table.py" "$data"
else
  "$python" "$root/reports/online_table.py" "$data" --update "$root/docs/experiments.md"
fi
exit $status
