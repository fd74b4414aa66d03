#!/usr/bin/env python3
"""The results table of docs/experiments.md, regenerated from run directories.

Usage: experiments_table.py RUNS_DIR [--update FILE]

RUNS_DIR holds one `ocplab run` directory per experiment, named after its
scenario (scripts/experiments.sh writes results/experiments/<name>/).  The table
puts each run's figures (summary.json) beside the thesis's where the thesis
states one, with the ratio thesis / ours.  With --update the table replaces the
text between the markers `<!-- experiments-table:begin -->` and
`<!-- experiments-table:end -->` in FILE (written whole: temporary + rename);
without it the table goes to stdout.  Exit code 2 when a run is missing or
unreadable (the message names it).
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import markers  # noqa: E402

# The thesis's statements per experiment: where it reports the experiment, and
# its mean feedback delay where it gives one (Secs. 6.3-6.6).
THESIS = [
    ("waypoint_step", "Fig. 6.4", 3.6e-3),
    ("step", "Table 6.3", 1.8e-3),
    ("step_payload", "Table 6.4", None),
    ("unmodelled_payload", "Fig. 6.14", None),
    ("obstacle", "Table 6.5", 1.8e-3),
    ("obstacle_payload", "Table 6.6", 1.8e-3),
    ("two_obstacles", "Table 6.7", 1.9e-3),
    ("formation_approach", "Sec. 6.6.1", None),
    ("formation_transport", "Sec. 6.6.2", 12.5e-3),
    ("formation_payload", "Table 6.8", 12.5e-3),
]
BEGIN, END = "<!-- experiments-table:begin -->", "<!-- experiments-table:end -->"


def mm(v):
    return "—" if v is None else f"{v * 1e3:.2f} mm"


def us(v):
    return "—" if v is None else f"{v * 1e6:.1f} µs"


def table(runs):
    lines = ["| scenario | thesis | status | p_rms | p_max | att_max | fd mean | thesis fd | thesis / ours | fd p99 | "
             "clearance | energy [N² s] | loop wall / simulated |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, ref, thesis_fd in THESIS:
        path = os.path.join(runs, name, "summary.json")
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{path}: no such file (run `ocplab run {name} --out {os.path.join(runs, name)}`)")
        with open(path) as f:
            s = json.load(f)
        tr, fd = s.get("tracking") or {}, s.get("feedback_delay_s") or {}
        mean = fd.get("mean")
        ratio = f"{thesis_fd / mean:.0f}×" if thesis_fd and mean else "—"
        clearance = s.get("min_obstacle_clearance_m")
        lines.append(
            f"| {name} | {ref} | {s.get('status')} | {mm(tr.get('p_rms'))} | {mm(tr.get('p_max'))} | "
            f"{tr.get('att_max', float('nan')):.4f} | {us(mean)} | "
            f"{'—' if thesis_fd is None else f'{thesis_fd * 1e3:g} ms'} | {ratio} | {us(fd.get('p99'))} | "
            f"{'—' if clearance is None else f'{clearance * 1e3:+.3f} mm'} | {s.get('energy', float('nan')):.2f} | "
            f"{s.get('wall_time_s', float('nan')):.2f} s / {s.get('simulated_s', float('nan')):.0f} s |")
    return "\n".join(lines) + "\n"


def main(argv):
    return markers.table_command(argv, __doc__.split("\n\n")[1], "experiments_table", table, BEGIN, END)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
