#!/usr/bin/env python3
"""Fig. 6.3's table (feedback against N, structured against condensed QP) from a sweep.

    python3 reports/fig63_table.py results/sweep_fig63

reads the sweep's sweep.csv and every point's steps.csv and prints the markdown table of
docs/sweeps.md: per N the mean, p50 and p99 of the measured feedback (steps.csv feedback_s)
for each QP solver, the ticks whose feedback was an interior point solve (qp_iterations > 0),
the condensed / structured ratio of the means and the share of ts.  A feedback at or above ts
is an overrun (it takes effect at the next tick).
"""
import csv
import os
import statistics
import sys


def quantile(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))]


def fmt(seconds):
    if seconds >= 1.0:
        return f"{seconds:.2f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds * 1e6:.1f} µs"


def main(sweep_dir):
    with open(os.path.join(sweep_dir, "sweep.csv"), newline="") as f:
        points = list(csv.DictReader(f))
    data = {}  # (N, solver) -> dict
    for p in points:
        steps_path = os.path.join(p["dir"], "steps.csv")
        if not os.path.exists(steps_path):
            steps_path = os.path.join(sweep_dir, os.path.basename(p["dir"]), "steps.csv")
        with open(steps_path, newline="") as f:
            steps = list(csv.DictReader(f))
        fb = [float(r["feedback_s"]) for r in steps]
        ts = float(p.get("controller.ts") or 0.1)
        data[(int(p["controller.N"]), p["controller.qp_solver"])] = {
            "mean": statistics.fmean(fb),
            "p50": quantile(fb, 0.5),
            "p99": quantile(fb, 0.99),
            "ipm": sum(1 for r in steps if int(r["qp_iterations"]) > 0),
            "ticks": len(steps),
            "ts": ts,
        }
    horizons = sorted({n for n, _ in data})
    print("| N | structured mean | structured p50 | structured p99 | IPM ticks (structured) "
          "| condensed mean | condensed p50 | condensed / structured | share of ts (structured) "
          "| share of ts (condensed) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in horizons:
        s = data.get((n, "structured"))
        c = data.get((n, "condensed"))
        cells = [str(n)]
        if s:
            cells += [fmt(s["mean"]), fmt(s["p50"]), fmt(s["p99"]), f"{s['ipm']} of {s['ticks']}"]
        else:
            cells += ["—"] * 4
        if c:
            over = c["p50"] >= c["ts"]
            cells += [fmt(c["mean"]), "overrun" if over else fmt(c["p50"])]
            cells += [f"{c['mean'] / s['mean']:.0f}×" if s else "—"]
        else:
            cells += ["—"] * 3
        cells += [f"{100 * s['mean'] / s['ts']:.3g} %" if s else "—"]
        cells += [("overrun" if c["p50"] >= c["ts"] else f"{100 * c['mean'] / c['ts']:.3g} %") if c else "—"]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
