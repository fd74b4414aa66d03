#!/usr/bin/env bash
# The energy study (docs/energy.md, issue 18): every thesis experiment of
# docs/experiments.md flown by each controller (rti, sqp, pid, geometric, lqr) with
# `ocplab sweep --set controller.scheme=...` into results/energy/<name>/, the sweep
# figures drawn by `ocplab report`, then reports/energy_table.py copies the data
# (sweep.csv, sweep.json, each point's summary.json, the figure) to
# docs/data/energy/<date>/ and rewrites the table of docs/energy.md.
#   scripts/energy.sh [--no-update] [--reuse]   (--reuse: keep sweeps already run)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
[ -x "$build/bin/ocplab" ] || bash "$root/scripts/build.sh"
out="$root/results/energy"
update=1 reuse=0
for a in "$@"; do
  case "$a" in
    --no-update) update=0 ;;
    --reuse) reuse=1 ;;
    *) echo "energy.sh: unknown argument $a" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
status=0
for name in waypoint_step step step_payload unmodelled_payload obstacle obstacle_payload two_obstacles \
            formation_approach formation_transport formation_payload; do
  if [ "$reuse" = 1 ] && [ -f "$out/$name/sweep.csv" ]; then continue; fi
  echo "energy.sh: $name"
  "$build/bin/ocplab" sweep "$name" --set controller.scheme=rti,sqp,pid,geometric,lqr --jobs "${JOBS:-2}" \
    --out "$out/$name" || status=1
  "$build/bin/ocplab" report "$out/$name" > /dev/null || status=1
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if [ "$update" = 1 ]; then
  "$python" "$root/reports/energy_table.py" "$out" --data "$root/docs/data/energy" --update "$root/docs/energy.md"
else
  "$python" "$root/reports/energy_table.py" "$out"
fi
exit $status
