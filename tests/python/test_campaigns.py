"""ocplab.sweep, ocplab.montecarlo and ocplab.tune from Python, against the files they write."""
import csv
import json

import pytest

import ocplab


def test_sweep_rows_and_files(small_step, tmp_path, cache):
    out = tmp_path / "sweep"
    res = ocplab.sweep(small_step, {"controller.N": [10, 20]}, out=str(out), plan_cache=cache)
    assert res["points"] == 2
    assert res["failed"] == 0
    assert [r["overrides"]["controller.N"] for r in res["rows"]] == ["10", "20"]
    assert all(r["status"] == "success" for r in res["rows"])
    with open(out / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["controller.N"] for r in rows] == ["10", "20"]
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.sweep(small_step, {"controller.N": [-1]}, out=str(tmp_path / "bad"), plan_cache=cache)
    assert "controller.N" in e.value.field


def test_sweep_accepts_the_cli_form(small_step, tmp_path, cache):
    res = ocplab.sweep(small_step, ["controller.W_p=10,20"], out=str(tmp_path / "s"), plan_cache=cache, jobs=2)
    assert res["points"] == 2 and res["failed"] == 0


def test_montecarlo_summary_and_runs(small_step, tmp_path, cache):
    out = tmp_path / "mc"
    res = ocplab.montecarlo(small_step, runs=3, seed=7, out=str(out), plan_cache=cache)
    assert res["runs"] == 3
    assert res["crashes"] == 0
    assert len(res["run_figures"]) == 3
    assert sorted(r["index"] for r in res["run_figures"]) == [0, 1, 2]
    with open(out / "montecarlo_summary.json") as f:
        summary = json.load(f)
    assert summary["runs"] == 3
    with pytest.raises(ocplab.ValidationError):
        ocplab.montecarlo(small_step, runs=3, shard="5/4", plan_cache=cache)


def test_tune_returns_the_tuned_scenario(small_step, tmp_path, cache):
    res = ocplab.tune(small_step, ["controller.W_p"], max_evals=3, out=str(tmp_path / "tune"), plan_cache=cache)
    assert res["evaluations"] <= 3
    assert isinstance(res["tuned"], ocplab.Scenario)
    assert (tmp_path / "tune" / "tuned.yaml").exists()
    best = res["params"][0]["best"]
    assert res["tuned"]["controller.W_p"] == pytest.approx(best, rel=1e-9)
    with pytest.raises(ocplab.ValidationError):
        ocplab.tune(small_step, ["controller.no_such_weight"], plan_cache=cache)


def test_sweep_of_a_scenario_built_from_text(small_step, tmp_path, cache):
    # No file behind it: the sweep edits the scenario's own text.
    s = ocplab.Scenario.from_yaml(small_step.source_yaml, "from_text")
    assert s.file == ""
    assert s["horizon.knots"] == 51
    res = ocplab.sweep(s, {"controller.W_u": [1, 2]}, out=str(tmp_path / "t"), plan_cache=cache)
    assert res["failed"] == 0
    assert res["scenario_file"] == ""


def test_compare_rows_and_unsupported(tmp_path, capfd):
    out = tmp_path / "compare"
    res = ocplab.compare(["cartpole_swingup", "planar_slalom"], backends=["altro", "rti"],
                         options={"altro.max_iterations_total": 2000}, out=str(out))
    assert res["dir"] == str(out)
    assert res["crashes"] == 0
    rows = res["rows"]
    assert len(rows) == 4
    assert {(r["scenario"], r["backend"]) for r in rows} == {
        (s, b) for s in ("cartpole_swingup", "planar_slalom") for b in ("altro", "rti")}
    # rti refuses terminal goals: rows with the reason, not failures.
    rti = [r for r in rows if r["backend"] == "rti"]
    assert all(r["status"] == "unsupported" and "terminal goal" in r["message"] for r in rti)
    altro = [r for r in rows if r["backend"] == "altro"]
    assert all(r["status"] in ("success", "acceptable") for r in altro)
    assert (out / "compare.csv").exists()
    assert capfd.readouterr().out == ""  # quiet without progress=True
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.compare("cartpole_swingup", backends="altro,no-such", out=str(tmp_path / "bad"))
    assert e.value.field == "--backends"
