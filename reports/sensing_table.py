#!/usr/bin/env python3
"""The ideal-against-realistic-sensing table of docs/experiments.md, from run summaries.

Usage: sensing_table.py DATA_DIR [--update FILE]

DATA_DIR holds DATA_DIR/ideal/<name>/summary.json and DATA_DIR/odometry/<name>/summary.json
per thesis experiment (scripts/sensing_experiments.sh writes docs/data/sensing/).  Each row
puts the experiment's true tracking errors (RMS and maximum position error, maximum attitude
error), obstacle clearance and status with ideal sensing beside those with the odometry
sensor and its EKF, and the odometry runs' estimate and raw-sample position errors (RMS).
With --update the table replaces the text between `<!-- sensing-table:begin -->` and
`<!-- sensing-table:end -->` in FILE; without it the table goes to stdout.  Exit code 2
when a summary is missing or unreadable (the message names it).
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import markers  # noqa: E402

EXPERIMENTS = ["waypoint_step", "step", "step_payload", "unmodelled_payload", "obstacle", "obstacle_payload",
               "two_obstacles", "formation_approach", "formation_transport", "formation_payload"]
BEGIN, END = "<!-- sensing-table:begin -->", "<!-- sensing-table:end -->"


def load(data, variant, name):
    path = os.path.join(data, variant, name, "summary.json")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file (scripts/sensing_experiments.sh writes it)")
    with open(path) as f:
        return json.load(f)


def mm(v):
    return "—" if v is None else f"{v * 1e3:.2f}"


def clearance(s):
    c = s.get("min_obstacle_clearance_m")
    return "—" if c is None else f"{c * 1e3:+.2f}"


def att(s):
    v = (s.get("tracking") or {}).get("att_max")
    return "—" if v is None else f"{v:.4f}"


def table(data):
    lines = ["| scenario | ideal: status | p_rms [mm] | p_max [mm] | att_max | clearance [mm] | "
             "odometry + EKF: status | p_rms [mm] | p_max [mm] | att_max | clearance [mm] | "
             "estimate p_rms [mm] | raw sample p_rms [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in EXPERIMENTS:
        ideal, odo = load(data, "ideal", name), load(data, "odometry", name)
        sensing = odo.get("sensing")
        if not sensing:
            raise ValueError(f"{name}: the odometry run has no sensing block")
        ti, to = ideal.get("tracking") or {}, odo.get("tracking") or {}
        lines.append(
            f"| {name} | {ideal.get('status')} | {mm(ti.get('p_rms'))} | {mm(ti.get('p_max'))} | {att(ideal)} | "
            f"{clearance(ideal)} | {odo.get('status')} | {mm(to.get('p_rms'))} | {mm(to.get('p_max'))} | {att(odo)} | "
            f"{clearance(odo)} | {mm(sensing['estimate_error'].get('p_rms'))} | "
            f"{mm(sensing['sample_error'].get('p_rms'))} |")
    return "\n".join(lines) + "\n"


def main(argv):
    return markers.table_command(argv, __doc__.split("\n\n")[1], "sensing_table", table, BEGIN, END)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
