#!/usr/bin/env python3
"""The energy table of docs/energy.md from the sweeps of scripts/energy.sh.

    energy_table.py RESULTS [--data DIR] [--update docs/energy.md]

RESULTS holds one `ocplab sweep` directory per experiment (controller.scheme the
only key).  Prints the table; with --data copies each sweep's sweep.csv,
sweep.json, its points' summary.json and the report's sweep_figures.png to
DIR/<date>/<experiment>/ and writes DIR/<date>/energy.csv; with --update replaces
the text between the energy-table markers of that file."""
import argparse
import csv
import datetime
import json
import os
import shutil
import sys

EXPERIMENTS = ["waypoint_step", "step", "step_payload", "unmodelled_payload", "obstacle", "obstacle_payload",
               "two_obstacles", "formation_approach", "formation_transport", "formation_payload"]
SCHEMES = ["rti", "sqp", "pid", "geometric", "lqr"]
BEGIN, END = "<!-- energy-table:begin -->", "<!-- energy-table:end -->"


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def read_sweep(d):
    with open(os.path.join(d, "sweep.csv")) as f:
        rows = list(csv.DictReader(f))
    out = {}
    for r in rows:
        out[r["controller.scheme"]] = r
    return out


def fmt(v, scale=1.0, digits=2):
    return "—" if v is None else f"{v * scale:.{digits}f}"


def compute_us(r):
    fb, prep = number(r.get("feedback_mean_s")), number(r.get("preparation_mean_s"))
    return None if fb is None else (fb + (prep or 0.0)) * 1e6


def table(results):
    lines = ["| experiment | controller | status | shaft energy [J] | effort [N² s] | p_rms [mm] | p_max [mm] | "
             "att_max | clearance [mm] | compute / tick, mean [µs] | feedback, median [µs] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for name in EXPERIMENTS:
        rows = results.get(name, {})
        for s in SCHEMES:
            r = rows.get(s)
            if r is None:
                lines.append(f"| {name} | {s} | not run | — | — | — | — | — | — | — | — |")
                continue
            lines.append("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
                name, s, r["status"], fmt(number(r["shaft_energy_J"])), fmt(number(r["energy"])),
                fmt(number(r["p_rms"]), 1e3), fmt(number(r["p_max"]), 1e3), fmt(number(r["att_max"]), 1, 4),
                fmt(number(r["min_obstacle_clearance_m"]), 1e3), fmt(compute_us(r), 1, 1),
                fmt(number(r["fd_p50_s"]), 1e6, 1)))
        ok = [(s, rows[s]) for s in SCHEMES if s in rows and rows[s]["status"] == "success"]
        if not ok:
            continue
        least = min(ok, key=lambda x: number(x[1]["shaft_energy_J"]))
        best = min(ok, key=lambda x: number(x[1]["p_rms"]))
        most = max(ok, key=lambda x: number(x[1]["shaft_energy_J"]))
        e_min, e_max = number(least[1]["shaft_energy_J"]), number(most[1]["shaft_energy_J"])
        verdicts.append(
            f"- **{name}**: least energy **{least[0]}** ({e_min:.2f} J, p_rms {number(least[1]['p_rms']) * 1e3:.2f} mm); "
            f"best tracking **{best[0]}** (p_rms {number(best[1]['p_rms']) * 1e3:.2f} mm, "
            f"{number(best[1]['shaft_energy_J']):.2f} J); spread {100.0 * (e_max - e_min) / e_min:.1f} % "
            f"({most[0]} spends most).")
    return "\n".join(lines), "\n".join(verdicts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--data")
    ap.add_argument("--update")
    a = ap.parse_args()
    results = {}
    for name in EXPERIMENTS:
        d = os.path.join(a.results, name)
        if os.path.isfile(os.path.join(d, "sweep.csv")):
            results[name] = read_sweep(d)
    if not results:
        sys.exit(f"energy_table.py: no sweeps under {a.results}")
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    tab, verdicts = table(results)
    if a.data:
        dest_root = os.path.join(a.data, date)
        os.makedirs(dest_root, exist_ok=True)
        with open(os.path.join(dest_root, "energy.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["experiment", "controller", "status", "shaft_energy_J", "energy_N2s", "p_rms_m", "p_max_m",
                        "att_max", "min_obstacle_clearance_m", "feedback_mean_s", "preparation_mean_s", "fd_p50_s", "wall_time_s"])
            for name in EXPERIMENTS:
                for s in SCHEMES:
                    r = results.get(name, {}).get(s)
                    if r:
                        w.writerow([name, s, r["status"], r["shaft_energy_J"], r["energy"], r["p_rms"], r["p_max"],
                                    r["att_max"], r["min_obstacle_clearance_m"], r["feedback_mean_s"],
                                    r["preparation_mean_s"], r["fd_p50_s"], r["wall_time_s"]])
        for name in results:
            src, dest = os.path.join(a.results, name), os.path.join(dest_root, name)
            os.makedirs(dest, exist_ok=True)
            for f in ("sweep.csv", "sweep.json", os.path.join("report", "sweep_figures.png")):
                if os.path.isfile(os.path.join(src, f)):
                    shutil.copy(os.path.join(src, f), os.path.join(dest, os.path.basename(f)))
            for point in sorted(os.listdir(src)):
                summary = os.path.join(src, point, "summary.json")
                if point.startswith("point_") and os.path.isfile(summary):
                    shutil.copy(summary, os.path.join(dest, point + "_summary.json"))
    block = (f"{BEGIN}\n_Regenerated {date} by `scripts/energy.sh` from the sweeps; data in "
             f"docs/data/energy/{date}/._\n\n{tab}\n\n{verdicts}\n{END}")
    if a.update:
        with open(a.update) as f:
            text = f.read()
        if BEGIN not in text or END not in text:
            sys.exit(f"energy_table.py: {a.update} has no {BEGIN} ... {END} markers")
        head, rest = text.split(BEGIN, 1)
        text = head + block + rest.split(END, 1)[1]
        with open(a.update, "w") as f:
            f.write(text)
    print(block)


if __name__ == "__main__":
    main()
