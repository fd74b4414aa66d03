#!/usr/bin/env python3
"""ocplab report: figures and an index.html for a run, plan or sweep directory.

Usage: ocplab_report.py DIR

A compare directory (`ocplab compare`, `ocplab compare-merge`) has compare.json and
compare.csv: convergence figures per scenario and performance profiles over the set
(reports/profiles.py).  A run directory (`ocplab run`) has steps.csv, summary.json and predictions.csv; a
plan directory (`ocplab plan`) has plan.csv and plan.json; a sweep directory
(`ocplab sweep`, `ocplab sweep-merge`) has sweep.csv and sweep.json, and its
points' run directories point_<i>/ when they are there; an attitude-errors directory
(`ocplab attitude-errors`) has attitude_errors.csv (Appendix A's figures).  The figures go to
DIR/report/ as PNG and PDF, with DIR/report/index.html showing them.  Exit code 2
for a directory that is none of these (the message names the missing file).
"""
import csv
import html
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import profiles  # noqa: E402


class ReportError(Exception):
    pass


def read_csv(path):
    if not os.path.isfile(path):
        raise ReportError(f"{path}: no such file")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise ReportError(f"{path}: no data rows")
    header = rows[0]
    columns = {name: [] for name in header}
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ReportError(f"{path}:{line}: expected {len(header)} values, got {len(row)}")
        for name, value in zip(header, row):
            columns[name].append(value)
    return header, columns


def floats(values):
    out = []
    for v in values:
        try:
            out.append(float(v))
        except ValueError:
            out.append(math.nan)
    return np.array(out)


def euler_deg(qw, qx, qy, qz):
    """Roll, pitch, yaw [deg] (z-y-x) of unit quaternions [w x y z]."""
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1, 1))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return np.degrees(roll), np.degrees(pitch), np.degrees(yaw)


class Figures:
    def __init__(self, out):
        self.out = out
        self.items = []  # (stem, caption)

    def save(self, fig, stem, caption):
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, stem + ".png"), dpi=110)
        fig.savefig(os.path.join(self.out, stem + ".pdf"))
        plt.close(fig)
        self.items.append((stem, caption))


def by_controller(cols):
    names = cols["controller"]
    groups = {}
    for i, n in enumerate(names):
        groups.setdefault(n, []).append(i)
    return {n: np.array(ix) for n, ix in groups.items()}


def sphere(ax, center, radius, **kw):
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    ax.plot_wireframe(center[0] + radius * np.cos(u) * np.sin(v), center[1] + radius * np.sin(u) * np.sin(v),
                      center[2] + radius * np.cos(v), **kw)


def box(ax, lo, hi):
    if lo is None or hi is None or any(v is None for v in lo + hi):
        return
    xs, ys, zs = [lo[0], hi[0]], [lo[1], hi[1]], [lo[2], hi[2]]
    for x in xs:
        for y in ys:
            ax.plot([x, x], [y, y], zs, color="0.6", lw=0.6)
        for z in zs:
            ax.plot([x, x], ys, [z, z], color="0.6", lw=0.6)
    for y in ys:
        for z in zs:
            ax.plot(xs, [y, y], [z, z], color="0.6", lw=0.6)


def run_report(d, figs):
    header, cols = read_csv(os.path.join(d, "steps.csv"))
    summary_path = os.path.join(d, "summary.json")
    if not os.path.isfile(summary_path):
        raise ReportError(f"{summary_path}: no such file")
    with open(summary_path) as f:
        summary = json.load(f)
    scene = summary.get("scene", {})
    t = floats(cols["t"])
    groups = by_controller(cols)

    # Tracking errors (eqs. 6.8-6.11).
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for ax, key, label in zip(axes.flat, ["e_p", "e_v", "e_att", "e_w"],
                              ["‖p_ref − p‖ [m]", "‖v_ref − v‖ [m/s]", "‖ΔΘ‖ [−]", "‖ω_ref − ω‖ [rad/s]"]):
        for name, ix in groups.items():
            ax.plot(t[ix], floats(cols[key])[ix], lw=0.8, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    figs.save(fig, "tracking_errors", "Tracking errors over time (eqs. 6.8–6.11), per controller.")

    # States against the reference.
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    first = next(iter(groups.values()))
    tt = t[first]
    for comp, style in zip(["x", "y", "z"], ["C0", "C1", "C2"]):
        axes[0].plot(tt, floats(cols["p" + comp])[first], style, lw=1, label="p" + comp)
        axes[0].plot(tt, floats(cols["ref_p" + comp])[first], style, lw=0.8, ls="--")
        axes[2].plot(tt, floats(cols["v" + comp])[first], style, lw=1, label="v" + comp)
        axes[2].plot(tt, floats(cols["ref_v" + comp])[first], style, lw=0.8, ls="--")
        axes[3].plot(tt, floats(cols["w" + comp])[first], style, lw=1, label="ω" + comp)
        axes[3].plot(tt, floats(cols["ref_w" + comp])[first], style, lw=0.8, ls="--")
    q = [floats(cols[c])[first] for c in ["qw", "qx", "qy", "qz"]]
    qr = [floats(cols["ref_" + c])[first] for c in ["qw", "qx", "qy", "qz"]]
    for (a, ar, name, style) in zip(euler_deg(*q), euler_deg(*qr), ["roll", "pitch", "yaw"], ["C0", "C1", "C2"]):
        axes[1].plot(tt, a, style, lw=1, label=name)
        axes[1].plot(tt, ar, style, lw=0.8, ls="--")
    for ax, label in zip(axes, ["p [m]", "attitude [deg]", "v [m/s]", "ω [rad/s]"]):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=3)
    axes[-1].set_xlabel("t [s]")
    figs.save(fig, "states", f"Flown states (solid) against the reference (dashed), controller {next(iter(groups))}.")

    # KKT and objective.
    fig, axes = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    for name, ix in groups.items():
        axes[0].semilogy(t[ix], np.maximum(floats(cols["kkt"])[ix], 1e-16), lw=0.8, label=name)
        axes[1].semilogy(t[ix], np.maximum(floats(cols["objective"])[ix], 1e-16), lw=0.8, label=name)
    axes[0].set_ylabel("QP KKT residual")
    axes[1].set_ylabel("QP objective")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    figs.save(fig, "solver", "KKT residual and objective of each step's QP (Figs. 6.5, 6.13).")

    # Soft constraints (controller.soft): the largest slack each step's QP accepted.
    if "max_slack" in cols:
        slack = floats(cols["max_slack"])
        if np.nanmax(slack) > 0:
            fig, ax = plt.subplots(figsize=(10, 3.5))
            for name, ix in groups.items():
                ax.semilogy(t[ix], np.maximum(slack[ix], 1e-12), lw=0.8, label=name)
            ax.axhline(1e-6, color="0.5", lw=0.6, ls="--")
            ax.set_ylabel("largest slack")
            ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            figs.save(fig, "soft_slack", f"Largest slack of a soft constraint in each step's QP; "
                                         f"{summary.get('soft_active_steps', 0)} steps above 1e-6 (dashed).")

    # Feedback delay histogram.
    delay = floats(cols["delay_s"]) * 1e6
    fig, ax = plt.subplots(figsize=(8, 4))
    positive = delay[delay > 0]
    if positive.size:
        bins = np.logspace(math.log10(max(positive.min(), 1e-3)), math.log10(positive.max() * 1.01), 40)
        ax.hist(positive, bins=bins, color="C0")
        ax.set_xscale("log")
    else:
        ax.text(0.5, 0.5, "zero delay (simulation.delay: zero)", ha="center", transform=ax.transAxes)
    fd = summary.get("feedback_delay_s", {})
    ax.set_xlabel("feedback delay [µs]")
    ax.set_ylabel("steps")
    if fd.get("mean") is not None:
        ax.set_title(f"mean {fd['mean'] * 1e6:.1f} µs, p99 {fd['p99'] * 1e6:.1f} µs, max {fd['max'] * 1e6:.1f} µs")
    figs.save(fig, "feedback_delay", "Distribution of the feedback delay fd (Figs. 6.12, 6.24, 6.49).")

    # Controls in rpm with their bounds.
    rpm_cols = [c for c in header if c.startswith("rpm")]
    fig, axes = plt.subplots(len(groups), 1, figsize=(10, 3.2 * len(groups)), sharex=True, squeeze=False)
    for ax, (name, ix) in zip(axes[:, 0], groups.items()):
        for c in rpm_cols:
            ax.step(t[ix], floats(cols[c])[ix], where="post", lw=0.7, label=c)
        for key, style in [("controller_input_rpm", "k--"), ("plan_input_rpm", "r:")]:
            b = scene.get(key)
            if b and all(v is not None for v in b):
                ax.axhline(b[0], color=style[0], ls=style[1:], lw=0.8)
                ax.axhline(b[1], color=style[0], ls=style[1:], lw=0.8, label=key.replace("_input_rpm", " bound"))
        ax.set_ylabel(f"{name} [rpm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t [s]")
    figs.save(fig, "controls", "Rotor commands in rpm with the controller's and the plan's bounds (Figs. 6.8, 6.26, 6.48).")

    # 3-D trajectory, corridor and obstacles.
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    for name, ix in groups.items():
        ax.plot(floats(cols["px"])[ix], floats(cols["py"])[ix], floats(cols["pz"])[ix], lw=1.2, label=f"flown {name}")
    ax.plot(floats(cols["ref_px"])[first], floats(cols["ref_py"])[first], floats(cols["ref_pz"])[first], "k--", lw=0.8,
            label="planned")
    for o in scene.get("obstacles", []):
        sphere(ax, o["center"], o["radius"], color="C3", lw=0.4)
        sphere(ax, o["center"], o["barrier_radius"], color="0.7", lw=0.2)
    box(ax, scene.get("position_lower"), scene.get("position_upper"))
    # Equal scales on the three axes, so that spheres look like spheres.
    limits = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    ax.set_box_aspect(limits[:, 1] - limits[:, 0])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    figs.save(fig, "trajectory_3d", "Flown against planned positions, the corridor (bounds) and the obstacles with their "
                                     "safety barriers (Figs. 6.27, 6.40, 6.50).")

    # Prediction horizons (Fig. 6.6).
    pred_path = os.path.join(d, "predictions.csv")
    if os.path.isfile(pred_path):
        _, pc = read_csv(pred_path)
        controller0 = next(iter(groups))
        sel = np.array([i for i, n in enumerate(pc["controller"]) if n == controller0])
        pt, ts, py = floats(pc["t"])[sel], floats(pc["t_stage"])[sel], floats(pc["py"])[sel]
        ticks = np.unique(pt)
        chosen = ticks[np.linspace(0, len(ticks) - 1, min(10, len(ticks))).astype(int)]
        fig, ax = plt.subplots(figsize=(10, 4))
        ax.plot(tt, floats(cols["py"])[first], "k", lw=1.2, label="flown p_y")
        ax.plot(tt, floats(cols["ref_py"])[first], "k--", lw=0.8, label="reference p_y")
        for c in chosen:
            m = pt == c
            ax.plot(ts[m], py[m], lw=1, marker=".", ms=3)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("p_y [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        figs.save(fig, "predictions", f"Prediction horizons of p_y at {len(chosen)} times (Fig. 6.6), controller {controller0}.")
    return summary


def plan_report(d, figs):
    header, cols = read_csv(os.path.join(d, "plan.csv"))
    summary = {}
    if os.path.isfile(os.path.join(d, "plan.json")):
        with open(os.path.join(d, "plan.json")) as f:
            summary = json.load(f)
    t = floats(cols["t"])
    states = [c for c in header[1:] if not c.startswith("f") and not c.startswith("u")]
    inputs = [c for c in header[1:] if c not in states]
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    groups = [("p", "p [m]"), ("q", "q [−]"), ("v", "v [m/s]"), ("w", "ω [rad/s]")]
    for ax, (prefix, label) in zip(axes, groups):
        for c in states:
            if c.startswith(prefix):
                ax.plot(t, floats(cols[c]), lw=1, label=c)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=4)
    axes[-1].set_xlabel("t [s]")
    figs.save(fig, "plan_states", "The plan's states (Figs. 6.9, 6.15, 6.21).")
    fig, ax = plt.subplots(figsize=(10, 4))
    for c in inputs:
        ax.step(t, floats(cols[c]), where="post", lw=0.7, label=c)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("input [N]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=6)
    figs.save(fig, "plan_controls", "The plan's inputs, held over each interval.")
    return summary


def numeric(values):
    try:
        [float(v) for v in values]
        return True
    except ValueError:
        return False


SWEEP_FIGURES = [
    ("fd_mean_s", "mean feedback delay [s]", True),
    ("fd_p99_s", "p99 feedback delay [s]", True),
    ("feedback_mean_s", "mean feedback computation [s]", True),
    ("preparation_mean_s", "mean preparation [s]", True),
    ("p_rms", "p_rms [m]", True),
    ("p_max", "p_max [m]", True),
    ("att_max", "att_max [−]", True),
    ("energy", "energy [N² s]", False),
    ("shaft_energy_J", "rotor shaft energy [J]", False),
    ("overshoot", "overshoot [fraction of the step]", False),
    ("settling_time_s", "settling time (2 % band) [s]", False),
    ("wall_time_s", "wall time [s]", True),
]


def sweep_report(d, figs):
    """Every figure of sweep.csv against the first varying numeric key (or the
    points, for categorical keys), one line per combination of the other keys;
    and the points' responses overlaid (Fig. 6.2) where their run directories are."""
    header, cols = read_csv(os.path.join(d, "sweep.csv"))
    info_path = os.path.join(d, "sweep.json")
    if not os.path.isfile(info_path):
        raise ReportError(f"{info_path}: no such file")
    with open(info_path) as f:
        info = json.load(f)
    keys = info.get("keys", [])
    for k in keys:
        if k not in cols:
            raise ReportError(f"{os.path.join(d, 'sweep.csv')}: no column for the swept key {k}")
    varying = [k for k in keys if len(set(cols[k])) > 1]
    x_key = next((k for k in varying if numeric(cols[k])), varying[0] if varying else None)
    series_keys = [k for k in varying if k != x_key]
    n = len(cols["index"])

    def label_of(i):
        return ", ".join(f"{k}={cols[k][i]}" for k in series_keys) or "all points"

    series = {}
    for i in range(n):
        series.setdefault(label_of(i), []).append(i)
    x_numeric = x_key is not None and numeric(cols[x_key])
    categories = sorted(set(cols[x_key]), key=cols[x_key].index) if x_key and not x_numeric else []

    def xs(ix):
        if x_key is None:
            return np.arange(len(ix))
        if x_numeric:
            return floats([cols[x_key][i] for i in ix])
        return np.array([categories.index(cols[x_key][i]) for i in ix], dtype=float)

    shown = [(f, label, log) for f, label, log in SWEEP_FIGURES if f in cols]
    rows_n = (len(shown) + 1) // 2
    fig, axes = plt.subplots(rows_n, 2, figsize=(11, 3.2 * rows_n), squeeze=False)
    for ax, (f, label, log) in zip(axes.flat, shown):
        for name, ix in series.items():
            order = np.argsort(xs(ix), kind="stable")
            x = xs(ix)[order]
            y = floats([cols[f][i] for i in ix])[order]
            if log and np.all(~np.isfinite(y) | (y > 0)) and np.any(np.isfinite(y)):
                ax.semilogy(x, y, marker="o", lw=1, label=name)
            else:
                ax.plot(x, y, marker="o", lw=1, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
        if categories:
            ax.set_xticks(range(len(categories)))
            ax.set_xticklabels(categories, rotation=20, fontsize=8)
        ax.set_xlabel(x_key or "point")
    for ax in list(axes.flat)[len(shown):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=7)
    figs.save(fig, "sweep_figures", f"The runs' figures against {x_key or 'the point'}"
                                    + (f", one line per {', '.join(series_keys)}" if series_keys else "")
                                    + " (Fig. 6.3 is the mean feedback delay against controller.N).")

    # Status of every point.
    statuses = cols.get("status", ["?"] * n)
    bad = [(cols["index"][i], statuses[i]) for i in range(n) if statuses[i] != "success"]

    # Responses: each point's position along the axis of largest motion, and its
    # position error, overlaid (Fig. 6.2 is the step's response against controller.ts).
    runs = []
    for i in range(n):
        pd = os.path.join(d, f"point_{cols['index'][i]}")
        if os.path.isfile(os.path.join(pd, "steps.csv")):
            _, pc = read_csv(os.path.join(pd, "steps.csv"))
            runs.append((i, pc))
    if runs:
        first = runs[0][1]
        # The axis along which the flight and its reference move most (a set-point
        # step has a constant reference: its motion is in the flown positions).
        ranges = [max(np.nanmax(floats(first[k + c])) - np.nanmin(floats(first[k + c])) for k in ("p", "ref_p"))
                  for c in "xyz"]
        comp = "xyz"[int(np.argmax(ranges))]
        fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
        for i, pc in runs:
            sel = np.array([j for j, name in enumerate(pc["controller"]) if name == pc["controller"][0]])
            t = floats(pc["t"])[sel]
            name = ", ".join(f"{k}={cols[k][i]}" for k in varying) or f"point {cols['index'][i]}"
            axes[0].plot(t, floats(pc["p" + comp])[sel], lw=1, label=name)
            axes[1].semilogy(t, np.maximum(floats(pc["e_p"])[sel], 1e-9), lw=0.8, label=name)
        axes[0].plot(floats(first["t"]), floats(first["ref_p" + comp]), "k--", lw=0.8, label="reference")
        axes[0].set_ylabel(f"p_{comp} [m]")
        axes[1].set_ylabel("‖p_ref − p‖ [m]")
        axes[1].set_xlabel("t [s]")
        for ax in axes:
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7, ncol=2)
        figs.save(fig, "sweep_responses", f"Every point's response along p_{comp} and its position error "
                                          "(Fig. 6.2 for a controller.ts sweep).")
    summary = {"status": "success" if not bad else f"{len(bad)} of {n} points not successful",
               "scenario": info.get("scenario", ""), "points": n,
               "keys": ", ".join(keys)}
    if bad:
        summary["message"] = "; ".join(f"point {ix}: {st}" for ix, st in bad[:10])
    return summary



def log_positive(values):
    """Values for a log axis: non-positive and missing ones as NaN (gaps in the line)."""
    return [v if isinstance(v, (int, float)) and v > 0 else float("nan") for v in values]


def compare_convergence(figs, scenario, rows, index, colors):
    """Primal infeasibility and objective against iteration and against time (log axis), one line
    per solver, each solver in its color of `colors` in every figure."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    drawn = 0
    for r in rows:
        log = r.get("iterations_log") or []
        if not log:
            continue
        drawn += 1
        it = [e.get("iteration", i) for i, e in enumerate(log)]
        t = [e.get("time_s") for e in log]
        obj = [e.get("objective") if e.get("objective") is not None else float("nan") for e in log]
        inf = log_positive([e.get("primal_infeasibility") for e in log])
        label = f"{r['solver']} ({r.get('status', '')})"
        style = {"lw": 1, "label": label, "color": colors[r["solver"]]}
        t = log_positive(t)  # the starting point (t = 0) has no place on the log axis
        axes[0][0].semilogy(it, inf, **style)
        axes[0][1].loglog(t, inf, **style)
        axes[1][0].plot(it, obj, **style)
        axes[1][1].semilogx(t, obj, **style)
    if drawn == 0:
        plt.close(fig)
        return
    axes[0][0].set_ylabel("primal infeasibility")
    axes[1][0].set_ylabel("objective")
    for ax in axes[1]:
        finite = [v for r in rows for e in (r.get("iterations_log") or []) for v in [e.get("objective")]
                  if isinstance(v, (int, float)) and math.isfinite(v)]
        if finite and min(finite) > 0 and max(finite) / min(finite) > 100:
            ax.set_yscale("log")
    axes[1][0].set_xlabel("iteration")
    axes[1][1].set_xlabel("time [s] (log)")
    for row in axes:
        for ax in row:
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in scenario)  # a name is free text
    figs.save(fig, f"convergence_{index}_{stem}",
              f"{scenario}: primal infeasibility and objective per iteration, against the iteration and the "
              "wall time, one line per solver (the solvers' own measures: each reports its own iterate).")


def profile_taus(profile_ratios):
    finite = [r for per in profile_ratios.values() for r in per.values() if math.isfinite(r)]
    top = max(finite + [2.0]) * 1.5
    n = 200
    return [top ** (i / (n - 1)) for i in range(n)]


def compare_profiles(figs, rows, tolerance, colors):
    solvers = sorted({r["solver"] for r in rows})
    problems = sorted({r["scenario"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (key, floor, what) in zip(axes, [("time_median_s", 0.0, "time"), ("iterations", 1.0, "iterations")]):
        measures = profiles.measures_from_rows(rows, key)
        taus = profile_taus(profiles.performance_ratios(measures, floor))
        rho = profiles.performance_profile(measures, taus, floor)
        for s in solvers:
            ax.step(taus, rho[s], where="post", lw=1.2, label=s, color=colors[s])
        ax.set_xscale("log", base=2)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(f"τ (within τ × the best {what})")
        ax.set_ylabel(f"fraction of the {len(problems)} problems solved")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    figs.save(fig, "performance_profiles",
              f"Dolan–Moré performance profiles over {len(problems)} problems: the fraction each solver solved "
              f"within τ times the best median time (left) and the best iteration count (right); solved = status "
              f"success or acceptable with c_max ≤ {tolerance:g}.")


def compare_table_html(rows):
    cols = ["scenario", "solver", "status", "optimum", "cost", "gap", "c_max", "kkt", "iterations",
            "time_median_s", "time_min_s", "time_max_s", "clearance_m", "message"]

    def cell(v):
        if isinstance(v, float):
            return f"{v:.6g}"
        return "" if v is None else str(v)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(cell(r.get(c)))}</td>" for c in cols) + "</tr>"
                   for r in rows)
    return f"<h2>compare.csv</h2><table class=\"rows\"><tr>{head}</tr>{body}</table>"


def compare_report(d, figs):
    path = os.path.join(d, "compare.json")
    with open(path) as f:
        try:
            doc = json.load(f)
        except ValueError as e:
            raise ReportError(f"{path}: not JSON ({e})")
    rows = doc.get("rows")
    if not isinstance(rows, list) or not rows:
        raise ReportError(f"{path}: no rows")
    scenarios = []
    for r in rows:
        if r["scenario"] not in scenarios:
            scenarios.append(r["scenario"])
    colors = {s: f"C{i % 10}" for i, s in enumerate(sorted({r["solver"] for r in rows}))}
    for i, sc in enumerate(scenarios):
        compare_convergence(figs, sc, [r for r in rows if r["scenario"] == sc], i, colors)
    tolerance = doc.get("c_max_tolerance", float("nan"))
    compare_profiles(figs, rows, tolerance, colors)
    solved = sum(1 for r in rows if r.get("solved"))
    summary = {"status": f"{solved} of {len(rows)} rows solved (c_max ≤ {tolerance:g})",
               "scenario": ", ".join(scenarios), "points": len(rows)}
    others = [f"{e['scenario']}: {', '.join(e['other_optima'])}" for e in doc.get("scenarios", []) if e.get("other_optima")]
    if others:
        summary["message"] = "other local optima than the best: " + "; ".join(others)
    summary["extra_html"] = compare_table_html(rows)
    return summary


ATTITUDE_ERRORS = [("dtheta", "ΔΘ (eq. 5.32)"), ("psi", "ψ residual, |r|² = Ψ (eq. A.13)"),
                   ("e_R", "e_R (eq. A.14, corrected)"), ("log", "log map, 2 log(q_e)")]


def attitude_errors_report(d, figs):
    """Appendix A's figures from `ocplab attitude-errors` (attitude_errors.csv)."""
    _, cols = read_csv(os.path.join(d, "attitude_errors.csv"))
    a = floats(cols["angle_deg"])
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for ax, (key, label) in zip(axes.flat, ATTITUDE_ERRORS):
        for comp, style in zip("xyz", ["-", "--", ":"]):
            ax.plot(a, floats(cols[f"{key}_{comp}"]), style, lw=1.2, label=f"{key}_{comp}")
        if key == "e_R":
            for comp in "xyz":
                ax.plot(a, floats(cols[f"e_R_matrix_{comp}"]), ".", ms=2, color="k",
                        label="matrix form" if comp == "x" else None)
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("rotation angle [deg]")
        ax.set_xticks(range(0, 361, 60))
    figs.save(fig, "attitude_error_vectors",
              "Fig. A.1: the attitude error vectors against the rotation angle (about (0, 1, 1)/√2), as the "
              "NMPC's residuals compute them; e_R's matrix form (eq. A.14) dotted, NaN at 180°.")
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(a, floats(cols["dtheta_norm"]), lw=1.5, label="‖ΔΘ‖ = |sin(θ/2)|")
    ax.plot(a, floats(cols["psi"]), lw=1.5, label="Ψ (matrix form, eq. A.13)")
    ax.plot(a, floats(cols["e_R_norm"]), "--", lw=1.2, label="‖e_R‖")
    ax.plot(a, floats(cols["log_norm"]), lw=1.5, label="‖2 log(q_e)‖ [rad]")
    ax.set_xlabel("rotation angle [deg]")
    ax.set_ylabel("error magnitude")
    ax.set_xticks(range(0, 361, 30))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    figs.save(fig, "attitude_error_magnitudes",
              "Fig. A.2: the error magnitudes: ‖ΔΘ‖ in [0, 1], Ψ in [0, 2], the log map's angle in [0, π].")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharex=True)
    for key, label in ATTITUDE_ERRORS:
        axes[0].plot(a, floats(cols[f"{key}_cost"]), lw=1.3, label=label)
        axes[1].plot(a, floats(cols[f"{key}_dcost"]), lw=1.3, label=label)
    axes[0].set_ylabel("cost rᵀr")
    axes[1].set_ylabel("d(rᵀr)/dθ [1/rad]")
    for ax in axes:
        ax.set_xlabel("rotation angle [deg]")
        ax.set_xticks(range(0, 361, 60))
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    figs.save(fig, "attitude_error_gradients",
              "The costs rᵀr of the NMPC's attitude residuals (weight 1) and their derivatives along the rotation, "
              "2 rᵀ J dq/dθ with J the residual's AD Jacobian: ΔΘ's and e_R's restoring gradient vanishes at 180°, "
              "Ψ's is largest there and flips sign, the log map's grows with the angle and flips sign.")
    return {}


def write_index(d, out, figs, summary, kind):
    rows = []
    for key in ["status", "message", "scenario", "points", "keys", "steps", "simulated_s", "wall_time_s", "backend", "iterations", "cost",
                "c_max", "solve_time_s", "min_obstacle_clearance_m", "energy", "non_optimal_steps"]:
        if key in summary:
            rows.append(f"<tr><th>{html.escape(key)}</th><td>{html.escape(str(summary[key]))}</td></tr>")
    for group in ["tracking", "feedback_delay_s"]:
        if isinstance(summary.get(group), dict):
            for k, v in summary[group].items():
                rows.append(f"<tr><th>{html.escape(group)}.{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>")
    body = [f"<h1>ocplab {kind} report: {html.escape(os.path.basename(os.path.abspath(d)))}</h1>",
            "<table>" + "".join(rows) + "</table>"]
    if "extra_html" in summary:
        body.append(summary["extra_html"])
    for stem, caption in figs.items:
        body.append(f'<figure><img src="{stem}.png" alt="{stem}"><figcaption>{html.escape(caption)} '
                    f'(<a href="{stem}.pdf">PDF</a>)</figcaption></figure>')
    page = ("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>ocplab report</title><style>"
            "body{font-family:sans-serif;max-width:1100px;margin:auto}img{max-width:100%}"
            "th{text-align:left;padding-right:1em}figure{margin:2em 0}"
            "table.rows{border-collapse:collapse;font-size:80%}table.rows td,table.rows th{border:1px solid #ccc;"
            "padding:2px 4px}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")
    tmp = os.path.join(out, "index.html.tmp")
    with open(tmp, "w") as f:
        f.write(page)
    os.replace(tmp, os.path.join(out, "index.html"))


def main(argv):
    if len(argv) != 2:
        print("usage: ocplab_report.py DIR", file=sys.stderr)
        return 2
    d = argv[1]
    try:
        if not os.path.isdir(d):
            raise ReportError(f"{d}: not a directory")
        out = os.path.join(d, "report")
        os.makedirs(out, exist_ok=True)
        figs = Figures(out)
        if os.path.isfile(os.path.join(d, "compare.json")):
            summary, kind = compare_report(d, figs), "compare"
        elif os.path.isfile(os.path.join(d, "attitude_errors.csv")):
            summary, kind = attitude_errors_report(d, figs), "attitude errors"
        elif os.path.isfile(os.path.join(d, "steps.csv")):
            summary, kind = run_report(d, figs), "run"
        elif os.path.isfile(os.path.join(d, "plan.csv")):
            summary, kind = plan_report(d, figs), "plan"
        elif os.path.isfile(os.path.join(d, "sweep.csv")):
            summary, kind = sweep_report(d, figs), "sweep"
        else:
            raise ReportError(f"{d}: not a run (steps.csv), plan (plan.csv), sweep (sweep.csv) or compare "
                              "(compare.json) directory, nor attitude errors (attitude_errors.csv)")
        write_index(d, out, figs, summary, kind)
    except ReportError as e:
        print(f"ocplab report: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {os.path.join(d, 'report', 'index.html')} ({len(figs.items)} figures, PNG and PDF)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
