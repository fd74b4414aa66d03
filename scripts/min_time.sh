#!/usr/bin/env bash
# The minimum-time experiments of docs/experiments.md: step_min_time and obstacle_min_time
# planned with ipopt (multiple shooting and collocation) and altro, then flown in closed
# loop (`ocplab run`, which plans with the scenario's ipopt, and `ocplab run --plan` on
# altro's plan.csv).  plan.json and summary.json go to docs/data/min_time/; the tables
# are printed for the page.
#   scripts/min_time.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCPLAB_BUILD_DIR:-$root/build}"
[ -x "$build/bin/ocplab" ] || bash "$root/scripts/build.sh"
runs="$root/results/min_time"
data="$root/docs/data/min_time"
mkdir -p "$runs" "$data"
for scenario in step_min_time obstacle_min_time; do
  for t in multiple_shooting collocation; do
    "$build/bin/ocplab" plan "$scenario" --transcription "$t" --out "$runs/${scenario}_$t"
    cp "$runs/${scenario}_$t/plan.json" "$data/${scenario}_$t.plan.json"
  done
  "$build/bin/ocplab" plan "$scenario" --backend altro --out "$runs/${scenario}_altro"
  cp "$runs/${scenario}_altro/plan.json" "$data/${scenario}_altro.plan.json"
  "$build/bin/ocplab" run "$scenario" --out "$runs/run_$scenario" --plan-cache "$runs/cache"
  cp "$runs/run_$scenario/summary.json" "$data/run_$scenario.summary.json"
  "$build/bin/ocplab" run "$scenario" --plan "$runs/${scenario}_altro/plan.csv" --out "$runs/run_${scenario}_altro"
  cp "$runs/run_${scenario}_altro/summary.json" "$data/run_${scenario}_altro.summary.json"
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
"$python" - "$data" <<'PY'
import json, os, sys
d = sys.argv[1]
print("| scenario | planner | status | final time [s] | dt [s] | cost | iterations | c_max | solve [s] |")
print("|---|---|---|---|---|---|---|---|---|")
for s in ["step_min_time", "obstacle_min_time"]:
    for p in ["multiple_shooting", "collocation", "altro"]:
        j = json.load(open(os.path.join(d, f"{s}_{p}.plan.json")))
        ft = j.get("final_time_s")
        name = "ipopt / " + p if p != "altro" else "altro"
        final = "—" if ft is None else format(ft, ".3f")
        dt = "—" if ft is None else format(j["dt"], ".4f")
        cmax = "—" if j["c_max"] is None else format(j["c_max"], ".1e")
        cost = "—" if j["cost"] is None else format(j["cost"], ".3f")
        its = str(j["iterations"])
        if "al_outer_iterations" in j:  # altro: iLQR iterations (AL iterations, projection steps)
            its += f" ({j['al_outer_iterations']} AL, {j['projection_iterations']} proj.)"
        print(f"| {s} | {name} | {j['status']} | {final} | {dt} | {cost} | {its} | {cmax} | "
              f"{j['solve_time_s']:.2f} |")
print()
print("| scenario | plan | run status | simulated [s] | p_rms [mm] | p_max [mm] | att_max | clearance [m] | effort [N² s] |")
print("|---|---|---|---|---|---|---|---|---|")
for s in ["step_min_time", "obstacle_min_time"]:
    for suffix, plan in [("", "ipopt / multiple_shooting"), ("_altro", "altro")]:
        j = json.load(open(os.path.join(d, f"run_{s}{suffix}.summary.json")))
        tr = j["tracking"]
        c = j.get("min_obstacle_clearance_m")
        clearance = "—" if c is None else format(c, ".3f")
        print(f"| {s} | {plan} | {j['status']} | {j['simulated_s']:.1f} | {1e3 * tr['p_rms']:.1f} | "
              f"{1e3 * tr['p_max']:.1f} | {tr['att_max']:.4f} | {clearance} | {j['energy']:.2f} |")
PY
