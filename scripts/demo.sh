#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job.
# Until the closed loop exists (issue: closed-loop experiments), the main job is
# `ocplab model` on the three thesis configurations, the plant verification and
# the offline plan of the thesis's step (Table 6.3) with Ipopt.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install_deps.sh"
bash "$root/scripts/build.sh"
build="${OCPLAB_BUILD_DIR:-$root/build}"
out="${OCPLAB_DEMO_OUT:-$root/results/demo}"
mkdir -p "$out"
echo "ocplab demo: the closed loop (ocplab run) is not built yet; showing the derived models, the plant"
echo "verification and an offline plan instead."
for config in single payload formation; do
  echo
  echo "=== ocplab model $config ==="
  "$build/bin/ocplab" model "$config"
  "$build/bin/ocplab" model "$config" --json > "$out/model_$config.json"
done
echo
echo "=== ocplab verify-plant ==="
"$build/bin/ocplab" verify-plant --csv "$out/verify_plant.csv"
echo
echo "=== ocplab plan step (1001 knots, Ipopt) ==="
"$build/bin/ocplab" plan step --out "$out/plan_step"
echo
echo "Results: $out (model_*.json, verify_plant.csv, plan_step/plan.csv, plan_step/plan.json)"
