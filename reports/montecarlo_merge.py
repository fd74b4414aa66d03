#!/usr/bin/env python3
"""Joins Monte Carlo campaigns run in chunks (`ocplab montecarlo ... --seed S`, one
directory per seed) into one set of figures.

Usage: montecarlo_merge.py DIR [DIR ...]

Each DIR holds montecarlo_summary.json and runs.csv of one campaign of the same
scenario with a distinct seed (run i of seed s draws from seed_seq(s, i), so the
chunks are distinct runs).  Prints one JSON object: runs, seeds, status_counts,
crashes, silent_nan, and median / p99 / max (min for the clearance) of
fallback_steps, recovery_steps (recovered runs with a fault), p_rms, p_max,
att_max, clearance and wall_time_s over every run.  Exit code 2 for a missing
file, a repeated seed or mixed scenarios (the message names them).
"""
import csv
import json
import math
import os
import sys


def stats(values, low=False):
    v = sorted(x for x in values if math.isfinite(x))  # inf: a run without obstacles has no clearance
    if not v:
        return None
    # The order statistics of ocplab montecarlo (control/montecarlo.cpp): the value at rank ceil(q n).
    def at(q):
        return v[min(len(v) - 1, math.ceil(q * len(v)) - 1)]

    out = {"count": len(v), "median": at(0.5), "p99": at(0.99), "max": v[-1]}
    if low:
        out["min"] = v[0]
    return out


def main(argv):
    if len(argv) < 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    rows, seeds, scenario, crashes, silent, status = [], [], None, 0, 0, {}
    try:
        for d in argv[1:]:
            with open(os.path.join(d, "montecarlo_summary.json")) as f:
                s = json.load(f)
            if scenario not in (None, s["scenario"]):
                raise ValueError(f"{d}: scenario {s['scenario']}, the others {scenario}")
            if s["seed"] in seeds:
                raise ValueError(f"{d}: seed {s['seed']} appears twice")
            scenario = s["scenario"]
            seeds.append(s["seed"])
            crashes += s["crashes"]
            silent += s["silent_nan"]
            for k, n in s["status_counts"].items():
                status[k] = status.get(k, 0) + n
            with open(os.path.join(d, "runs.csv"), newline="") as f:
                rows += list(csv.DictReader(f))
    except (OSError, KeyError, ValueError) as e:
        print(f"montecarlo_merge: error: {e}", file=sys.stderr)
        return 2

    def col(name, where=lambda r: True):
        out = []
        for r in rows:
            if where(r):
                try:
                    out.append(float(r[name]))
                except ValueError:
                    out.append(math.nan)
        return out

    faulted = lambda r: r["fault"] != "" and r["recovered"] == "1"  # noqa: E731
    merged = {"scenario": scenario, "seeds": seeds, "runs": len(rows), "status_counts": status, "crashes": crashes,
              "silent_nan": silent, "faults": sum(1 for r in rows if r["fault"]),
              "not_recovered": sum(1 for r in rows if r["fault"] and r["recovered"] != "1"),
              "fallback_steps": stats(col("fallback_steps")), "recovery_steps": stats(col("recovery_steps", faulted)),
              "p_rms": stats(col("p_rms")), "p_max": stats(col("p_max")), "att_max": stats(col("att_max")),
              "clearance": stats(col("clearance"), low=True),
              "penetrations": sum(1 for x in col("clearance") if x < 0), "wall_time_s": stats(col("wall_time_s"))}
    if rows and "relaxed_steps" in rows[0]:  # campaigns since the soft barriers (2026-12-18)
        merged["infeasible_open_loop_steps"] = int(sum(col("infeasible_open_loop_steps")))
        merged["relaxed_steps"] = int(sum(col("relaxed_steps")))
        merged["soft_active_steps"] = stats(col("soft_active_steps"))
        merged["max_slack"] = stats(col("max_slack"))
    print(json.dumps(merged, indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
