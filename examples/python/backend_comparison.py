#!/usr/bin/env python3
"""A table of every planning backend on one scenario: status, iterations, cost, c_max, time.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/backend_comparison.py [--quick] [--out DIR]

Each backend plans the same scenario from the same initial guess (ocplab.plan); the
table goes to stdout and to DIR/backends.csv.
"""
import argparse
import csv
import os

import ocplab


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="51 knots instead of 1001 (for the tests)")
    ap.add_argument("--scenario", default="step")
    ap.add_argument("--out", default="results/example_backend_comparison")
    args = ap.parse_args()
    s = ocplab.Scenario.load(args.scenario)
    if args.quick:
        s.update({"horizon.knots": 51, "horizon.dt": s["horizon.dt"] * 20})
    runs = [("ipopt", "multiple_shooting"), ("ipopt", "collocation"), ("altro", ""), ("nlopt-slsqp", "")]
    rows = []
    for backend, transcription in runs:
        p = ocplab.plan(s, backend=backend, transcription=transcription)
        rows.append({"backend": backend, "transcription": p.transcription or "-", "status": p.status,
                     "iterations": p.iterations, "cost": p.cost, "c_max": p.c_max, "time_s": p.solve_time_s})
    print("%-12s %-18s %-14s %6s %14s %10s %9s" % ("backend", "transcription", "status", "iter", "cost", "c_max", "time_s"))
    for r in rows:
        print("%-12s %-18s %-14s %6d %14.6g %10.2e %9.3f" % (r["backend"], r["transcription"], r["status"],
                                                          r["iterations"], r["cost"], r["c_max"], r["time_s"]))
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "backends.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print("wrote", path)
    if not any(r["status"] in ("success", "acceptable") for r in rows):
        raise SystemExit("no backend planned the scenario")


if __name__ == "__main__":
    main()
