#!/usr/bin/env python3
"""The large-rotation table of docs/attitude.md from the sweeps of scripts/attitude.sh.

Usage: attitude_table.py DIR [--update FILE [--csv FILE]]

DIR holds one `ocplab sweep <scenario> --set controller.attitude_error=...` directory per
scenario (DIR/<scenario>/sweep.csv and its point_<i>/ run directories).  For every point:
the rotation angle between q and its set point over time (2 acos |q_ref . q|), its largest
value, the times until it stays below 5 and 1 degrees, its final value, the net rotation
about the set point's axis (the integral of the body rate along it: the short way gives
the set-point angle, the long way its complement of opposite sign), the peak body rate,
the run's effort (N^2 s) and mean feedback time.  With --update, the table replaces the
text between `<!-- attitude-table:begin -->` and `<!-- attitude-table:end -->` in FILE;
with --csv, the same figures are written to that CSV file too (the committed data).
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import markers  # noqa: E402

BEGIN, END = "<!-- attitude-table:begin -->", "<!-- attitude-table:end -->"


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def settle_time(t, angle, band):
    """The first time after which the angle stays below band (None if it ends above)."""
    last_above = None
    for ti, a in zip(t, angle):
        if a >= band:
            last_above = ti
    if angle[-1] >= band:
        return None
    return 0.0 if last_above is None else last_above


def point_figures(d):
    rows = read_rows(os.path.join(d, "steps.csv"))
    t = [float(r["t"]) for r in rows]
    angle, net = [], 0.0
    q0 = [float(rows[0][f"ref_q{c}"]) for c in "wxyz"]
    axis = q0[1:]
    n = math.sqrt(sum(a * a for a in axis))
    axis = [a / n for a in axis]
    for i, r in enumerate(rows):
        q = [float(r[f"q{c}"]) for c in "wxyz"]
        qr = [float(r[f"ref_q{c}"]) for c in "wxyz"]
        dot = min(1.0, abs(sum(a * b for a, b in zip(q, qr))))
        angle.append(math.degrees(2.0 * math.acos(dot)))
        if i + 1 < len(rows):
            w = [float(r[f"w{c}"]) for c in "xyz"]
            net += sum(a * b for a, b in zip(w, axis)) * (t[i + 1] - t[i])  # body rate about the axis
    peak_w = max(math.sqrt(sum(float(r[f"w{c}"]) ** 2 for c in "xyz")) for r in rows)
    return {"max_deg": max(angle), "t5": settle_time(t, angle, 5.0), "t1": settle_time(t, angle, 1.0),
            "final_deg": angle[-1], "net_deg": math.degrees(net), "peak_w": peak_w, "duration": t[-1]}


def fmt(v, spec):
    return "—" if v is None else format(v, spec)


COLUMNS = ["scenario", "scheme", "attitude_error", "status", "max_deg", "t5", "t1", "final_deg", "net_deg", "peak_w",
           "effort", "feedback_mean_s"]


def points(root):
    """One dict of COLUMNS per point of every sweep under root."""
    out = []
    for scenario in sorted(os.listdir(root)):
        sweep = os.path.join(root, scenario, "sweep.csv")
        if not os.path.isfile(sweep):
            continue
        for p in read_rows(sweep):
            f = point_figures(os.path.join(root, scenario, f"point_{p['index']}"))
            f.update(scenario=scenario, scheme=p.get("controller.scheme", "rti"),
                     attitude_error=p["controller.attitude_error"], status=p["status"], effort=float(p["energy"]),
                     feedback_mean_s=float(p["feedback_mean_s"]))
            out.append(f)
    return out


def write_csv(path, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow(["" if r[c] is None else r[c] for c in COLUMNS])
    os.replace(tmp, path)


def table(rows):
    lines = ["| scenario | scheme | attitude_error | status | largest angle [°] | below 5° after [s] | below 1° after [s] | "
             "final angle [°] | net rotation about the axis [°] | peak ‖ω‖ [rad/s] | effort [N² s] | "
             "feedback mean [ms] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for f in rows:
        lines.append(f"| {f['scenario']} | {f['scheme']} | `{f['attitude_error']}` | {f['status']} | {f['max_deg']:.1f} | "
                     f"{fmt(f['t5'], '.1f')} | {fmt(f['t1'], '.1f')} | {f['final_deg']:.2g} | {f['net_deg']:.1f} | "
                     f"{f['peak_w']:.2f} | {f['effort']:.3g} | {1e3 * f['feedback_mean_s']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv):
    args = argv[1:]
    if len(args) not in (1, 3, 5) or (len(args) >= 3 and args[1] != "--update") or (len(args) == 5 and args[3] != "--csv"):
        print("usage: attitude_table.py DIR [--update FILE [--csv FILE]]", file=sys.stderr)
        return 2
    rows = points(args[0])
    text = table(rows)
    if len(args) >= 3:
        error = markers.replace_between(args[2], BEGIN, END, text)
        if error:
            print(f"attitude_table.py: {error}", file=sys.stderr)
            return 2
        print(f"updated {args[2]}")
        if len(args) == 5:
            write_csv(args[4], rows)
            print(f"wrote {args[4]}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
