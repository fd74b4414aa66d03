"""ocplab.plan: any backend, a result with arrays that equal plan.csv, errors with the field."""
import csv
import json
import os

import numpy as np
import pytest

import ocplab


def read_plan_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return header, values


@pytest.mark.parametrize("backend", ["altro", "ipopt"])
def test_plan_arrays_equal_plan_csv(small_step, tmp_path, backend):
    out = tmp_path / backend
    p = ocplab.plan(small_step, backend=backend, out=str(out))
    assert p.ok, p.message
    assert p.status in ("success", "acceptable")
    assert p.backend == backend
    assert p.c_max <= 1e-5
    assert p.iterations > 0
    assert np.isfinite(p.cost)
    knots, nx, nu = 51, len(p.state_names), len(p.input_names)
    assert (nx, nu) == (13, 6)
    # Shapes and dtypes, one knot per row.
    assert p.t.shape == (knots,) and p.t.dtype == np.float64
    assert p.states.shape == (knots, nx) and p.states.dtype == np.float64
    assert p.inputs.shape == (knots - 1, nu) and p.inputs.dtype == np.float64
    assert p.states.flags["C_CONTIGUOUS"]
    # The goal is reached: the last knot's position.
    np.testing.assert_allclose(p.states[-1, :3], [0, 5, 5], atol=1e-5)
    # Values against the file the same call wrote (plan.csv prints 10 significant digits).
    header, values = read_plan_csv(out / "plan.csv")
    assert header == ["t"] + p.state_names + p.input_names
    np.testing.assert_allclose(values[:, 0], p.t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(values[:, 1:1 + nx], p.states, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(values[:-1, 1 + nx:], p.inputs, rtol=1e-8, atol=1e-9)
    with open(out / "plan.json") as f:
        summary = json.load(f)
    assert summary["status"] == p.status
    assert summary["cost"] == pytest.approx(p.cost, rel=1e-12)
    assert p.summary["iterations"] == p.iterations
    assert len(p.summary["iterations_log"]) >= p.iterations


def test_the_arrays_own_their_memory(small_step):
    p = ocplab.plan(small_step, backend="altro")
    states = p.states
    del p
    # The array outlives the result object that made it (it holds the buffer).
    assert np.all(np.isfinite(states))
    assert states.base is not None


def test_progress_callback_sees_every_iteration(small_step):
    seen = []
    p = ocplab.plan(small_step, backend="altro", progress=seen.append)
    assert p.ok
    assert len(seen) >= p.iterations
    assert {"iteration", "objective", "primal_infeasibility", "time_s"} <= set(seen[-1])


def test_an_exception_in_the_callback_stops_the_solve(small_step):
    def stop(record):
        if record["iteration"] >= 2:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        ocplab.plan(small_step, backend="ipopt", progress=stop)


def test_other_backends_and_transcriptions(small_step):
    colloc = ocplab.plan(small_step, backend="ipopt", transcription="collocation")
    assert colloc.ok, colloc.message
    assert colloc.transcription == "collocation"
    ms = ocplab.plan(small_step, backend="ipopt", transcription="multiple_shooting")
    assert ms.ok
    assert ms.transcription == "multiple_shooting"
    # Different discretizations of the same problem (2 s intervals): both reach the goal.
    for p in (colloc, ms):
        np.testing.assert_allclose(p.states[-1, :3], [0, 5, 5], atol=1e-5)


def test_bad_backend_and_options_name_the_field(small_step):
    with pytest.raises(ocplab.ValidationError):
        ocplab.plan(small_step, backend="no-such-backend")
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.plan(small_step, backend="ipopt", transcription="no-such-transcription")
    assert "transcription" in e.value.field
    # Backend options are checked by the backend when it is made.
    bad = small_step.with_values({"planner.backend": "altro", "planner.options": {"no_such_option": 1}})
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.plan(bad)
    assert "no_such_option" in str(e.value)


def test_a_failed_plan_writes_no_plan_csv(small_step, tmp_path):
    s = small_step.with_values({"planner.backend": "ipopt", "planner.options": {"max_iter": 1}})
    p = ocplab.plan(s, out=str(tmp_path))
    assert not p.ok
    assert not os.path.exists(tmp_path / "plan.csv")
    assert os.path.exists(tmp_path / "plan.json")


def test_guess_from_a_plan(small_step, tmp_path):
    first = ocplab.plan(small_step, backend="ipopt", out=str(tmp_path / "first"))
    assert first.ok
    again = ocplab.plan(small_step, backend="ipopt", guess=str(tmp_path / "first" / "plan.csv"))
    assert again.ok
    assert again.cost == pytest.approx(first.cost, rel=1e-6)
    assert again.iterations < first.iterations
    # Another model's plan is refused with the file named.
    other = ocplab.plan("planar_slalom", backend="altro", out=str(tmp_path / "planar"))
    assert other.ok
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.plan(small_step, guess=str(tmp_path / "planar" / "plan.csv"))
    assert "plan.csv" in str(e.value)
