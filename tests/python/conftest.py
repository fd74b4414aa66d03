"""Shared fixtures of the Python module's tests: a small step scenario and a plan cache."""
import pytest

import ocplab


@pytest.fixture
def small_step():
    """The shipped step scenario on 51 knots of 2 s (the same 100 s), flown for 10 s."""
    s = ocplab.Scenario.load("step")
    s.update({"horizon.knots": 51, "horizon.dt": 2.0, "simulation.duration": 10.0})
    return s


@pytest.fixture
def cache(tmp_path):
    return str(tmp_path / "plan_cache")
