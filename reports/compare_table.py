#!/usr/bin/env python3
"""The solver-comparison table of docs/benchmarks.md, regenerated from a compare directory.

Usage: compare_table.py COMPARE_DIR [--marker NAME] [--update FILE]

COMPARE_DIR was written by `ocplab compare` (or `compare-merge`).  One line per scenario,
one column per solver: status, cost (with its gap to the best solved cost when above
1e-4), iterations and median time; then the per-scenario best and the solvers that stopped
at another local optimum.  With --update the table replaces the text between
`<!-- NAME:begin -->` and `<!-- NAME:end -->` in FILE (NAME default compare-table; written
whole: temporary + rename); without it the table goes to stdout.  Exit code 2 when the
directory or a marker is missing.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import markers  # noqa: E402


def fmt(v, digits=6):
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def cell(r):
    status = r.get("status", "")
    if status == "unsupported":
        return "unsupported"
    text = status if status != "success" else "ok"
    if r.get("cost") is not None:
        text += f", {fmt(r['cost'])}"
        gap = r.get("gap")
        if isinstance(gap, float) and gap > 1e-4:
            text += f" (+{gap:.2%})"
    if r.get("iterations") is not None:
        text += f", {r['iterations']} it"
    if r.get("time_median_s") is not None:
        text += f", {r['time_median_s']:.3g} s"
    if status not in ("unsupported", "crash") and not r.get("solved"):
        text += f", c_max {fmt(r.get('c_max'), 2)}"
    return text


def table(doc):
    rows = doc["rows"]
    solvers = []
    for r in rows:
        if r["solver"] not in solvers:
            solvers.append(r["solver"])
    by = {(r["scenario"], r["solver"]): r for r in rows}
    lines = ["| scenario | " + " | ".join(solvers) + " | best cost (solver) per discretization | other local optima (same discretization) |",
             "|---" * (len(solvers) + 3) + "|"]
    for e in doc["scenarios"]:
        sc = e["scenario"]
        cells = [cell(by[(sc, s)]) if (sc, s) in by else "" for s in solvers]
        per = e.get("best_by_discretization") or {}
        best = "; ".join(f"{d}: {fmt(b['cost'])} ({b['solver']})" for d, b in sorted(per.items(), reverse=True))
        best = best or "none solved"
        others = ", ".join(e["other_optima"]) or "—"
        lines.append(f"| {sc} | " + " | ".join(cells) + f" | {best} | {others} |")
    tol = doc.get("c_max_tolerance")
    lines.append("")
    lines.append(f"Cells: status (ok = success), cost (+gap to the best solved cost of the row's scenario, "
                 f"when above {doc.get('same_optimum_gap')}), iterations, median time of {doc['campaign']['repeat']} "
                 f"solve(s); c_max where the row is not solved (solved: success or acceptable with "
                 f"c_max ≤ {tol}).")
    return "\n".join(lines) + "\n"


def main(argv):
    args = argv[1:]
    marker, update = "compare-table", None
    if "--marker" in args:
        i = args.index("--marker")
        marker = args[i + 1]
        del args[i:i + 2]
    if "--update" in args:
        i = args.index("--update")
        update = args[i + 1]
        del args[i:i + 2]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    path = os.path.join(args[0], "compare.json")
    if not os.path.isfile(path):
        print(f"compare_table: error: {path}: no such file", file=sys.stderr)
        return 2
    with open(path) as f:
        text = table(json.load(f))
    if update is None:
        sys.stdout.write(text)
        return 0
    error = markers.replace_between(update, f"<!-- {marker}:begin -->", f"<!-- {marker}:end -->", text)
    if error:
        print(f"compare_table: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
