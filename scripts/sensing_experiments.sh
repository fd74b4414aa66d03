#!/usr/bin/env bash
# Flies every closed-loop experiment of the thesis (as scripts/experiments.sh) twice:
# with ideal sensing (the exact state at each tick, the shipped files) and with the
# RotorS-like odometry sensor and the EKF (`--set simulation.sensor.model=odometry`,
# docs/scenarios.md "simulation.sensor").  The runs go to results/sensing/<variant>/<name>/,
# their summary.json files to docs/data/sensing/<variant>/<name>/, and the table of
# docs/experiments.md "Ideal and realistic sensing" is rewritten from them
# (reports/sensing_table.py).  Builds first if needed.
#   scripts/sensing_experiments.sh [--no-update] [--only-odometry]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
[ -x "$build/bin/ocplab" ] || bash "$root/scripts/build.sh"
out="$root/results/sensing"
data="$root/docs/data/sensing"
update=1
variants="ideal odometry"
for arg in "$@"; do
  case "$arg" in
    --no-update) update=0 ;;
    --only-odometry) variants="odometry" ;;
    *) echo "usage: $0 [--no-update] [--only-odometry]" >&2; exit 2 ;;
  esac
done
status=0
for variant in $variants; do
  sets=()
  [ "$variant" = odometry ] && sets=(--set simulation.sensor.model=odometry)
  for name in waypoint_step step step_payload unmodelled_payload obstacle obstacle_payload two_obstacles \
              formation_approach formation_transport formation_payload; do
    echo "sensing_experiments.sh: $variant $name"
    "$build/bin/ocplab" run "$name" --out "$out/$variant/$name" "${sets[@]}" || status=1
    mkdir -p "$data/$variant/$name"
    cp "$out/$variant/$name/summary.json" "$data/$variant/$name/summary.json"
  done
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if [ "$update" = 0 ]; then
  "$python" "$root/reports/sensing_table.py" "$data"
else
  "$python" "$root/reports/sensing_table.py" "$data" --update "$root/docs/experiments.md"
fi
exit $status
