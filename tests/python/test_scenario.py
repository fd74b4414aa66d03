"""ocplab.Scenario: load, read and set keys by path through the strict loader, write YAML."""
import os

import pytest

import ocplab


def test_load_by_name_and_path():
    s = ocplab.Scenario.load("step")
    assert s.name == "step"
    assert s.file.endswith("step.yaml")
    again = ocplab.Scenario.load(s.file)
    assert again.yaml() == s.yaml()
    assert "step" in ocplab.shipped_scenarios()
    assert "planar_slalom" in ocplab.shipped_scenarios()


def test_get_resolved_values_and_defaults():
    s = ocplab.Scenario.load("step")
    assert s["horizon.knots"] == 1001
    assert s["horizon.dt"] == pytest.approx(0.1)
    assert s["controller.N"] == 20
    assert s["planner.backend"] == "ipopt"
    assert s.get("no.such.key") is None
    assert s.get("no.such.key", 7) == 7
    assert "controller.N" in s
    with pytest.raises(KeyError):
        s["controller.no_such_key"]
    # A default the file does not write is resolved (the controller's scheme).
    assert s.get("controller.scheme") is not None


def test_set_validates_and_keeps_the_scenario_on_error():
    s = ocplab.Scenario.load("step")
    s["controller.N"] = 40
    assert s["controller.N"] == 40
    s.set("planner.backend", "altro")
    assert s["planner.backend"] == "altro"
    before = s.yaml()
    with pytest.raises(ocplab.ValidationError) as e:
        s["controller.N"] = -3
    assert e.value.field == "controller.N"
    assert "controller.N" in str(e.value)
    assert s.yaml() == before  # unchanged
    with pytest.raises(ocplab.ValidationError) as e:
        s["controller.no_such_key"] = 1
    assert e.value.field == "controller.no_such_key"
    with pytest.raises(ocplab.ValidationError) as e:
        s["planner.backend"] = "no-such-backend"
    assert e.value.field == "planner.backend"
    with pytest.raises(TypeError):
        s["controller.N"] = object()
    assert isinstance(e.value, ValueError)


def test_update_is_all_or_nothing_and_with_values_copies():
    s = ocplab.Scenario.load("step")
    with pytest.raises(ocplab.ValidationError):
        s.update({"controller.N": 30, "horizon.knots": 0})
    assert s["controller.N"] == 20
    t = s.with_values({"controller.N": 30, "bounds.p": {"lower": [-3, -1, 3], "upper": [3, 15, 7]}})
    assert t["controller.N"] == 30
    assert t["bounds.p.lower"] == [-3, -1, 3]
    assert s["controller.N"] == 20


def test_numpy_values_are_accepted():
    np = pytest.importorskip("numpy")
    s = ocplab.Scenario.load("step")
    s["goal.p"] = np.array([0.0, 4.0, 5.0])
    assert s["goal.p"] == [0.0, 4.0, 5.0]
    s["controller.N"] = np.int64(25)
    assert s["controller.N"] == 25


def test_write_and_from_yaml_round_trip(tmp_path):
    s = ocplab.Scenario.load("obstacle")
    s["controller.N"] = 30
    path = tmp_path / "mine.yaml"
    s.write(str(path))
    back = ocplab.Scenario.load(str(path))
    assert back.yaml() == s.yaml()
    text = ocplab.Scenario.from_yaml(s.yaml(), "mine")
    assert text["controller.N"] == 30
    with pytest.raises(ocplab.ValidationError):
        ocplab.Scenario.from_yaml("name: x\nhorizon: {knots: -1}\n", "bad")


def test_unknown_scenario_names_the_field():
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.Scenario.load("no_such_scenario")
    assert e.value.field == "scenario"


def test_model_matches_the_cli_keys():
    m = ocplab.model("formation")
    for key in ("mass", "com", "inertia", "vehicles"):
        assert key in m
    assert m["mass"] > 0
    assert len(m["vehicles"]) == 2
    single = ocplab.model("single")
    assert single["mass"] < m["mass"]
    planar = ocplab.model("planar_slalom")
    assert planar["family"] == "planar"
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.model("no_such_configuration")
    assert e.value.field == "configuration"


def test_backends_registry():
    ids = [b["id"] for b in ocplab.backends()]
    assert ids == ["ipopt", "rti", "altro", "nlopt-slsqp"]
    altro = next(b for b in ocplab.backends() if b["id"] == "altro")
    assert altro["available"]
    assert len(altro["options"]) > 3


def test_data_directory_holds_the_scenarios():
    assert os.path.isdir(os.path.join(ocplab.data_directory(), "problems", "freeflyer", "scenarios"))


def test_list_items_by_index():
    s = ocplab.Scenario.load("two_obstacles")
    first = s["obstacles.0"]
    assert set(first) >= {"center", "radius"}
    assert s["obstacles.1.radius"] > 0
    assert s.get("obstacles.9") is None
    assert s.get("obstacles.x") is None
