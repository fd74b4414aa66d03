#!/usr/bin/env bash
# The attitude-error study of docs/attitude.md: Appendix A's figures from
# `ocplab attitude-errors` (drawn by `ocplab report`), and the large-rotation set points
# yaw170 and roll90 flown with every controller.attitude_error under the rti and sqp
# schemes (`ocplab sweep`), whose table replaces the one in docs/attitude.md.
# Data into docs/data/attitude/ (the sweeps' run directories into results/attitude/).
#   scripts/attitude.sh [--no-update]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
[ -x "$build/bin/ocplab" ] || bash "$root/scripts/build.sh"
data="$root/docs/data/attitude"
runs="$root/results/attitude"
mkdir -p "$data" "$runs"
"$build/bin/ocplab" attitude-errors --out "$data/errors"
"$build/bin/ocplab" report "$data/errors"

for scenario in yaw170 roll90; do
  "$build/bin/ocplab" sweep "$scenario" --set controller.scheme=rti,sqp \
      --set controller.attitude_error=dtheta,psi,e_R,log --jobs 2 --out "$runs/$scenario"
  mkdir -p "$data/$scenario"
  cp "$runs/$scenario/sweep.csv" "$runs/$scenario/sweep.json" "$data/$scenario/"
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if [ "${1:-}" = "--no-update" ]; then
  "$python" "$root/reports/attitude_table.py" "$runs"
else
  "$python" "$root/reports/attitude_table.py" "$runs" --update "$root/docs/attitude.md" \
      --csv "$data/large_rotations.csv"
fi
