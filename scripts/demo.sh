#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: `ocplab run` on the
# built-in default scenario (the one-obstacle experiment of the thesis, Sec. 6.5.1):
# the offline plan (Ipopt, cached under results/.plan_cache), then the NMPC flying
# it on the CVODE plant for 100 s.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install_deps.sh"
bash "$root/scripts/build.sh"
build="${OCPLAB_BUILD_DIR:-$root/build}"
out="${OCPLAB_DEMO_OUT:-$root/results/demo}"
cd "$root"
echo
echo "=== ocplab run (default scenario: obstacle) ==="
status=0
"$build/bin/ocplab" run --out "$out" || status=$?
if [ "$status" -eq 0 ]; then
  echo
  echo "=== ocplab report ==="
  "$build/bin/ocplab" report "$out" || status=$?
fi
echo
echo "Results: $out/summary.json (status, tracking errors, feedback delay, obstacle clearance, energy),"
echo "         $out/steps.csv (one row per control step), $out/predictions.csv, $out/run.yaml (the resolved scenario)."
echo "Report:  $out/report/index.html (figures as PNG and PDF)."
if [ -d "$build/python/ocplab" ]; then
  echo "Python:  PYTHONPATH=$build/python /usr/bin/python3 -c 'import ocplab; print(ocplab.plan(\"step\", backend=\"altro\"))'"
  echo "         (docs/python.md; examples in examples/python/)."
fi
exit $status
