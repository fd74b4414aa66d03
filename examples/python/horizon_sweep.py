#!/usr/bin/env python3
"""Feedback time and tracking against the NMPC horizon N, plotted with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/horizon_sweep.py [--quick] [--out DIR]

Sweeps controller.N on the step experiment (one closed loop per N, through ocplab.sweep)
and draws the mean feedback time and the RMS position error against N.
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ocplab  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a short flight and three horizons (for the tests)")
    ap.add_argument("--out", default="results/example_horizon_sweep")
    args = ap.parse_args()
    s = ocplab.Scenario.load("step")
    horizons = [10, 20, 40, 80]
    if args.quick:
        s.update({"horizon.knots": 51, "horizon.dt": 2.0, "simulation.duration": 10.0})
        horizons = [10, 20, 40]
    res = ocplab.sweep(s, {"controller.N": horizons}, out=os.path.join(args.out, "sweep"),
                       plan_cache=os.path.join(args.out, "plan_cache"))
    rows = sorted(res["rows"], key=lambda r: int(r["overrides"]["controller.N"]))
    n = [int(r["overrides"]["controller.N"]) for r in rows]
    feedback_us = [1e6 * r["feedback_mean_s"] for r in rows]
    p_rms_mm = [1e3 * r["p_rms"] for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    a.plot(n, feedback_us, "o-")
    a.set_xlabel("horizon N")
    a.set_ylabel("mean feedback time [us]")
    b.plot(n, p_rms_mm, "o-")
    b.set_xlabel("horizon N")
    b.set_ylabel("position error, RMS [mm]")
    fig.tight_layout()
    png = os.path.join(args.out, "horizon_sweep.png")
    fig.savefig(png, dpi=120)
    for row in zip(n, feedback_us, p_rms_mm):
        print("N %3d  feedback mean %7.1f us  p_rms %7.3f mm" % row)
    print("wrote", png)
    if res["failed"]:
        raise SystemExit("%d points did not succeed" % res["failed"])


if __name__ == "__main__":
    main()
