#!/usr/bin/env python3
"""A scenario built in Python (a 3 m diagonal move past a sphere), planned and flown.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/custom_scenario.py [--quick] [--out DIR]

Starts from the shipped obstacle scenario's text, changes goal, obstacle and horizon by
key path (each change validated by the strict loader), writes the result as YAML,
plans it with ALTRO and flies it; prints the figures of the run and where it wrote them.
"""
import argparse
import os

import ocplab


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a coarse plan and a 20 s flight (for the tests)")
    ap.add_argument("--out", default="results/example_custom_scenario")
    args = ap.parse_args()
    s = ocplab.Scenario.from_yaml(ocplab.Scenario.load("obstacle").source_yaml, "diagonal_past_a_sphere")
    s.update({
        "name": "diagonal_past_a_sphere",
        "description": "3 m diagonal move past a sphere, built in Python",
        "goal.p": [1.5, 3.0, 5.5],
        "obstacles": [{"center": [0.8, 1.5, 5.2], "radius": 0.3, "margin": 0.1}],
        "planner.backend": "altro",
        "horizon.knots": 101 if args.quick else 601,
        "horizon.dt": 0.6 if args.quick else 0.1,
    })
    if args.quick:
        s["simulation.duration"] = 20.0
    os.makedirs(args.out, exist_ok=True)
    s.write(os.path.join(args.out, "scenario.yaml"))
    plan = ocplab.plan(s, out=os.path.join(args.out, "plan"))
    print(plan)
    if not plan.ok:
        raise SystemExit("planning failed: " + plan.message)
    run = ocplab.run(s, plan=os.path.join(args.out, "plan", "plan.csv"), out=os.path.join(args.out, "run"))
    t = run.summary["tracking"]
    print("%s: %d steps, p_rms %.4f m, p_max %.4f m, clearance %.3f m" % (
        run.status, run.summary["steps"], t["p_rms"], t["p_max"], run.summary["min_obstacle_clearance_m"]))
    print("wrote", args.out)
    if not run.ok or run.summary["min_obstacle_clearance_m"] < 0:
        raise SystemExit("the flight failed or entered the barrier")


if __name__ == "__main__":
    main()
