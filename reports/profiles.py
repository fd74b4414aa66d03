"""Dolan-More performance profiles (E. D. Dolan, J. J. More, "Benchmarking optimization
software with performance profiles", Math. Program. 91:201-213, 2002).

For solvers s and problems p with a measure t_ps (time, iterations) where s solved p:
the ratio r_ps = t_ps / min over solvers of t_ps (infinite where s did not solve p, and
for every solver on a problem no solver solved), and the profile
rho_s(tau) = |{p : r_ps <= tau}| / |P| over all problems P.  Plain Python, no numpy.
"""
import math


def performance_ratios(measures, floor=0.0):
    """measures: {solver: {problem: value}}, value None where the solver did not solve the
    problem (a problem missing from a solver's dict counts as not solved).  Values are
    raised to `floor` first (iteration counts: floor 1, so that 0 iterations is not a 0/0).
    Returns {solver: {problem: ratio}}, math.inf where not solved."""
    problems = sorted({p for per in measures.values() for p in per})
    best = {}
    for p in problems:
        solved = [max(v[p], floor) for v in measures.values() if v.get(p) is not None]
        best[p] = min(solved) if solved else None
    ratios = {}
    for s, per in measures.items():
        ratios[s] = {}
        for p in problems:
            v = per.get(p)
            if v is None or best[p] is None:
                ratios[s][p] = math.inf
            elif best[p] == 0.0:
                ratios[s][p] = 1.0 if max(v, floor) == 0.0 else math.inf
            else:
                ratios[s][p] = max(v, floor) / best[p]
    return ratios


def performance_profile(measures, taus, floor=0.0):
    """{solver: [rho_s(tau) for tau in taus]}: the fraction of all problems that solver s
    solved within tau times the best measure."""
    ratios = performance_ratios(measures, floor)
    out = {}
    for s, per in ratios.items():
        n = len(per)
        out[s] = [sum(1 for r in per.values() if r <= tau) / n if n else 0.0 for tau in taus]
    return out


def measures_from_rows(rows, key):
    """{solver: {scenario: rows' `key`}} from compare.json rows; None unless the row is solved
    (status success/acceptable with c_max below the campaign's tolerance, the row's "solved")."""
    out = {}
    for r in rows:
        value = r.get(key)
        ok = bool(r.get("solved")) and isinstance(value, (int, float)) and math.isfinite(value)
        out.setdefault(r["solver"], {})[r["scenario"]] = float(value) if ok else None
    return out
