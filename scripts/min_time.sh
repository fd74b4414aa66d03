#!/usr/bin/env bash
# The minimum-time experiments of docs/experiments.md: step_min_time and obstacle_min_time
# planned with ipopt (multiple shooting and collocation) and offered to altro (which
# refuses: supports()), then flown in closed loop (`ocplab run`).  plan.json and
# summary.json go to docs/data/min_time/; the table is printed for the page.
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
  "$build/bin/ocplab" plan "$scenario" --backend altro --out "$runs/${scenario}_altro" || true
  cp "$runs/${scenario}_altro/plan.json" "$data/${scenario}_altro.plan.json"
  "$build/bin/ocplab" run "$scenario" --out "$runs/run_$scenario" --plan-cache "$runs/cache"
  cp "$runs/run_$scenario/summary.json" "$data/run_$scenario.summary.json"
done
python="${OCPLAB_PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
"$python" - "$data" <<'PY'
import json, os, sys
d = sys.argv[1]
print("| scenario | planner | status | final time [s] | dt [s] | iterations | c_max | solve [s] |")
print("|---|---|---|---|---|---|---|---|")
for s in ["step_min_time", "obstacle_min_time"]:
    for p in ["multiple_shooting", "collocation", "altro"]:
        j = json.load(open(os.path.join(d, f"{s}_{p}.plan.json")))
        ft = j.get("final_time_s")
        name = "ipopt / " + p if p != "altro" else "altro"
        final = "—" if ft is None else format(ft, ".3f")
        dt = "—" if ft is None else format(j["dt"], ".4f")
        cmax = "—" if j["c_max"] is None else format(j["c_max"], ".1e")
        print(f"| {s} | {name} | {j['status']} | {final} | {dt} | {j['iterations']} | {cmax} | "
              f"{j['solve_time_s']:.2f} |")
print()
print("| scenario | run status | simulated [s] | p_rms [mm] | p_max [mm] | att_max | clearance [m] | effort [N² s] |")
print("|---|---|---|---|---|---|---|---|")
for s in ["step_min_time", "obstacle_min_time"]:
    j = json.load(open(os.path.join(d, f"run_{s}.summary.json")))
    tr = j["tracking"]
    c = j.get("min_obstacle_clearance_m")
    clearance = "—" if c is None else format(c, ".3f")
    print(f"| {s} | {j['status']} | {j['simulated_s']:.1f} | {1e3 * tr['p_rms']:.1f} | {1e3 * tr['p_max']:.1f} | "
          f"{tr['att_max']:.4f} | {clearance} | {j['energy']:.2f} |")
PY
