#!/usr/bin/env python3
"""The Python module's overhead against the CLI, measured side by side (A B A B ...).

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/python_overhead.py [--repeat R] [--bin build/bin/ocplab]

Times the same work both ways, alternating: `ocplab plan step --backend altro` (1001
knots) and a 100 s `ocplab run step` with a warm plan cache, each writing its directory.
The CLI's times include starting the process; the module's include Scenario.load and
making the result arrays.  Prints medians and the ratio Python / CLI.
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

import ocplab


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin", "ocplab"))
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="ocplab_overhead_")
    cache = os.path.join(tmp, "cache")
    quiet = {"stdout": subprocess.DEVNULL, "check": True}
    subprocess.run([args.bin, "run", "step", "--plan-cache", cache, "--out", os.path.join(tmp, "warm")], **quiet)
    work = {
        "plan step (altro, 1001 knots)": (
            lambda: subprocess.run([args.bin, "plan", "step", "--backend", "altro", "--out", os.path.join(tmp, "pc")],
                                   **quiet),
            lambda: ocplab.plan(ocplab.Scenario.load("step"), backend="altro", out=os.path.join(tmp, "pp"))),
        "run step (100 s, cached plan)": (
            lambda: subprocess.run([args.bin, "run", "step", "--plan-cache", cache, "--out", os.path.join(tmp, "rc")],
                                   **quiet),
            lambda: ocplab.run(ocplab.Scenario.load("step"), plan_cache=cache, out=os.path.join(tmp, "rp"))),
    }
    print("%-32s %12s %12s %8s" % ("work", "CLI [s]", "Python [s]", "ratio"))
    for name, (cli, py) in work.items():
        a, b = [], []
        for _ in range(args.repeat):
            a.append(timed(cli))
            b.append(timed(py))
        ma, mb = statistics.median(a), statistics.median(b)
        print("%-32s %12.4f %12.4f %8.3f" % (name, ma, mb, mb / ma))


if __name__ == "__main__":
    main()
