#!/usr/bin/env bash
# Runs every closed-loop experiment of the thesis (docs/experiments.md) with
# `ocplab run` into results/experiments/<name>/ and regenerates the results
# table of docs/experiments.md from those runs.  Builds first if needed.
#   scripts/experiments.sh [--no-update]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
[ -x "$build/bin/ocplab" ] || bash "$root/scripts/build.sh"
out="$root/results/experiments"
mkdir -p "$out"
status=0
for name in waypoint_step step step_payload unmodelled_payload obstacle obstacle_payload two_obstacles \
            formation_approach formation_transport formation_payload; do
  echo "experiments.sh: $name"
  "$build/bin/ocplab" run "$name" --out "$out/$name" || status=1
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if [ "${1:-}" = "--no-update" ]; then
  "$python" "$root/reports/experiments_table.py" "$out"
else
  "$python" "$root/reports/experiments_table.py" "$out" --update "$root/docs/experiments.md"
fi
exit $status
