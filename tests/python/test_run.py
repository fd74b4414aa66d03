"""ocplab.run: the closed loop from Python, steps as arrays equal to steps.csv."""
import csv
import json
import math

import numpy as np
import pytest

import ocplab


def read_steps_csv(path):
    with open(path) as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    return header, rows


def test_run_summary_and_steps_equal_the_files(small_step, tmp_path, cache):
    out = tmp_path / "run"
    r = ocplab.run(small_step, out=str(out), plan_cache=cache)
    assert r.ok, r.message
    assert r.status == "success"
    with open(out / "summary.json") as f:
        summary = json.load(f)
    assert r.summary["steps"] == summary["steps"]
    assert r.summary["tracking"]["p_rms"] == pytest.approx(summary["tracking"]["p_rms"], rel=1e-12)
    header, rows = read_steps_csv(out / "steps.csv")
    assert r.columns == header
    assert len(rows) == summary["steps"] == len(r.steps["t"])
    for j, name in enumerate(header):
        column = r.steps[name]
        if isinstance(column, list):  # controller, status, source
            assert column == [row[j] for row in rows], name
            continue
        assert column.dtype == np.float64 and column.shape == (len(rows),)
        expected = np.array([float(row[j]) if row[j] != "" else math.nan for row in rows])
        np.testing.assert_allclose(column, expected, rtol=1e-9, atol=1e-6 if name == "t" else 1e-12,
                                   equal_nan=True, err_msg=name)
    assert r.plans and r.plans[0]["scenario"] == "step"
    # The vehicle moved towards the plan: the position error stays small.
    assert np.max(r.steps["e_p"]) < 0.5


def test_run_without_out_writes_nothing(small_step, tmp_path, cache, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = ocplab.run(small_step, plan_cache=cache)
    assert r.ok
    assert r.dir == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan_cache"]


def test_run_tracks_a_given_plan(small_step, tmp_path, cache):
    p = ocplab.plan(small_step, backend="altro", out=str(tmp_path / "plan"))
    assert p.ok
    r = ocplab.run(small_step, plan=str(tmp_path / "plan" / "plan.csv"), plan_cache=cache)
    assert r.ok, r.message
    assert r.plans[0]["file"].endswith("plan.csv")
    with pytest.raises(ocplab.ValidationError):
        ocplab.run("planar_slalom", plan=str(tmp_path / "plan" / "plan.csv"), plan_cache=cache)


def test_progress_callback_per_tick(small_step, cache):
    ticks = []
    r = ocplab.run(small_step, plan_cache=cache, progress=ticks.append)
    assert r.ok
    plan_lines = [t for t in ticks if "plan" in t]
    loop = [t for t in ticks if "t" in t]
    assert len(plan_lines) == 1
    assert len(loop) == r.summary["steps"]


def test_bad_controller_settings_are_rejected_before_anything_runs(small_step, tmp_path, cache):
    with pytest.raises(ocplab.ValidationError) as e:
        small_step["controller.ts"] = -0.1
    assert e.value.field == "controller.ts"
    bad = small_step.with_values({"controller.options": {"no_such_rti_option": 1}})
    with pytest.raises(ocplab.ValidationError):
        ocplab.run(bad, out=str(tmp_path / "bad"), plan_cache=cache)
    assert not (tmp_path / "bad" / "steps.csv").exists()


def test_progress_true_prints_a_line_per_simulated_second(small_step, cache, capfd):
    r = ocplab.run(small_step, plan_cache=cache, progress=True)
    assert r.ok
    lines = capfd.readouterr().out.splitlines()
    flight = [line for line in lines if line.strip().startswith("t ")]
    assert len([line for line in lines if line.startswith("plan step")]) == 1
    assert len(flight) == 11  # the first tick, then every whole second of the 10 s
    quiet = ocplab.run(small_step, plan_cache=cache)
    assert quiet.ok
    assert capfd.readouterr().out == ""


def test_an_online_run_reports_its_plans_and_the_plan_in_use_per_step(tmp_path):
    s = ocplab.Scenario.load("online_obstacle")
    s["simulation.duration"] = 8.0
    s["simulation.online.period_s"] = 3.0
    s["simulation.online.synchronous"] = True
    s["simulation.online.latency_s"] = 0.2
    r = ocplab.run(s, out=str(tmp_path / "online"))
    assert r.ok, r.message
    online = r.summary["online"]
    assert online["replans"] == 2 and online["failed"] == 0
    used = [p for p in online["plans"] if p["outcome"] == "used" and p["id"] > 0]
    assert used and all(p["t_used"] >= p["t_start"] + 0.2 - 1e-9 for p in used)
    ids = r.steps["plan_id"]
    assert ids[0] == 0 and ids[-1] == used[-1]["id"]
    assert np.all(r.steps["plan_age_s"] >= 0.0)
    assert "started" in r.steps["planner_event"] and "used" in r.steps["planner_event"]
