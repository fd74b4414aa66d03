#!/usr/bin/env python3
"""The table of docs/experiments.md's "Planning in flight" section, from run summaries.

Usage: online_table.py DATA_DIR [--update FILE]

DATA_DIR holds <run>/summary.json for the runs of scripts/online_experiments.sh.  With
--update the table replaces the text between `<!-- online-table:begin -->` and
`<!-- online-table:end -->` in FILE (written whole); without it the table goes to stdout.
Exit code 2 when a run is missing or unreadable (the message names it).
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import markers  # noqa: E402

RUNS = [
    ("online_obstacle", "no offline plan: ALTRO re-plans in flight"),
    ("obstacle_altro_offline", "the same flight on ALTRO's offline plan"),
    ("appearing_obstacle", "a sphere appears on the path at t = 8 s"),
    ("crossing_obstacle", "crossing sphere, re-planned (shipped)"),
    ("crossing_no_replanning", "crossing sphere, the first plan only"),
    ("crossing_thesis_nmpc_no_replanning", "the same, NMPC without barriers (the thesis's)"),
    ("crossing_thesis_nmpc", "NMPC without barriers, re-planned from snapshots"),
    ("crossing_thesis_nmpc_predicted", "NMPC without barriers, planner knows the motion"),
]
BEGIN, END = "<!-- online-table:begin -->", "<!-- online-table:end -->"


def mm(v):
    return "—" if v is None else f"{v * 1e3:+.1f} mm" if abs(v) < 1 else f"{v:+.2f} m"


def table(data):
    lines = ["| run | what | status | plans used / failed / late | latency p50 / max | plan age max | "
             "clearance | p_max vs plan | final distance to goal | fd mean / p99 | loop wall |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, what in RUNS:
        path = os.path.join(data, name, "summary.json")
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{path}: no such file (run scripts/online_experiments.sh)")
        with open(path) as f:
            s = json.load(f)
        o = s.get("online")
        if o:
            plans = f"{o['used']} / {o['failed']} / {o['late']}"
            lat = o["latency_s"]
            latency = f"{lat['p50'] * 1e3:.0f} / {lat['max'] * 1e3:.0f} ms" if o["replans"] > 0 else "—"
            age = f"{o['plan_age_s']['max']:.1f} s"
        else:
            plans, latency, age = "offline", "—", "—"
        tr, fd = s.get("tracking") or {}, s.get("feedback_delay_s") or {}
        final = s.get("final_goal_distance_m")
        lines.append(
            f"| {name} | {what} | {s.get('status')} | {plans} | {latency} | {age} | "
            f"{mm(s.get('min_obstacle_clearance_m'))} | {tr.get('p_max', float('nan')) * 1e3:.1f} mm | "
            f"{'—' if final is None else f'{final * 1e3:.2f} mm'} | "
            f"{fd.get('mean', float('nan')) * 1e6:.1f} / {fd.get('p99', float('nan')) * 1e6:.1f} µs | "
            f"{s.get('wall_time_s', float('nan')):.2f} s |")
    return "\n".join(lines) + "\n"


def main(argv):
    return markers.table_command(argv, __doc__.split("\n\n")[1], "online_table", table, BEGIN, END)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
