"""The spec's pydantic models: values of every wrong kind refused in the project's one-line
messages (never pydantic's wording), the line of the field in the file, records built in
Python taken as given (no second degree conversion), the budget held by planner.load_problem,
and specs with and without double support loaded, written out and accepted by the schema."""

import copy
import dataclasses
import math
import re

import jsonschema
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import planner
from planner.errors import SpecError
from planner.spec.loader import load_problem
from planner.spec.model import Waypoint
from planner.spec.schema import spec_schema

BASE = {
    "terrain": {"points": [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.6, "heading": 0}, {"x": 1.8, "z": 1.10, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.4},
    "solver": {"planner": "greedy"},
}
#: Every key path of BASE's sections with a scalar or list value, and optional keys.
KEYS = ["robot.com_offset", "robot.step_length", "robot.leg_length", "robot.friction",
        "robot.mass", "com_path.start.x", "com_path.start.heading", "com_path.waypoints",
        "com_path.z_samples", "com_path.max_d2z", "gait.apex_velocity", "gait.first_foot",
        "gait.max_steps", "gait.transition_window", "gait.double_support",
        "gait.double_support_profile", "gait.apex_velocities", "solver.phase",
        "solver.grid_step", "solver.planner", "solver.velocity_levels", "terrain.points",
        "terrain.no_step", "name"]
#: Phrases of pydantic's own messages.
PYDANTIC = re.compile(r"Input should|Field required|Extra inputs|validation error|"
                      r"Unexpected keyword|pydantic|type=|For further information")


def edited(key: str, value) -> dict:
    out = copy.deepcopy(BASE)
    *parents, last = key.split(".")
    node = out
    for part in parents:
        node = node.setdefault(part, {})
    node[last] = value
    return out


ODD = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.text(max_size=5),
                st.floats(allow_nan=True), st.lists(st.integers(-3, 3), max_size=3),
                st.dictionaries(st.sampled_from(["x", "a", "generator"]), st.integers(0, 2),
                                max_size=2))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(key=st.sampled_from(KEYS), value=ODD)
def test_a_value_of_any_kind_is_accepted_or_refused_in_one_line_of_our_words(key, value):
    try:
        load_problem(edited(key, value))
    except SpecError as exc:
        message = str(exc)
        assert "\n" not in message and not PYDANTIC.search(message), message
        assert message.startswith("<mapping>: ") and exc.field, message
        assert key.split(".")[0] in exc.field, (key, message)


@pytest.mark.parametrize("key, value", [("gait.double_support", -1), ("robot.mass", "heavy"),
                                        ("com_path.waypoints", []), ("solver.phase", "rk4"),
                                        ("robot.wings", 2)])
def test_a_file_s_error_names_the_line_that_gives_the_field(tmp_path, key, value):
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(edited(key, value), sort_keys=False))
    with pytest.raises(SpecError) as info:
        load_problem(path)
    match = re.match(rf"{re.escape(str(path))}:([0-9]+): {re.escape(key)}: ", str(info.value))
    assert match, str(info.value)
    line = path.read_text().splitlines()[int(match[1]) - 1]       # found independently
    assert line.strip().startswith(key.split(".")[-1] + ":"), line
    assert info.value.field == key


def test_a_missing_key_names_its_section_s_line(tmp_path):
    raw = copy.deepcopy(BASE)
    del raw["gait"]["goal_x"]
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    with pytest.raises(SpecError) as info:
        load_problem(path)
    line = int(str(info.value).split(":")[1])
    assert path.read_text().splitlines()[line - 1] == "gait:"
    assert info.value.field == "gait.goal_x" and "missing required key" in str(info.value)


def test_the_budget_is_planner_load_problem_s_and_names_the_file_and_line(tmp_path):
    raw = edited("solver.grid_step", 1e-4)
    raw["solver"]["work_budget"] = 1.0
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    problem = load_problem(path)                  # the spec layer validates only
    assert problem.solver.work_budget == 1.0
    with pytest.raises(SpecError, match=r"solver\.work_budget = 1 s") as info:
        planner.load_problem(path)
    assert re.match(rf"{re.escape(str(path))}:[0-9]+: ", str(info.value))
    assert planner.load_problem(path, budget=False) == problem


def test_records_built_in_python_keep_their_values_in_radians():
    spec = load_problem(edited("com_path.start.heading", 30))
    assert spec.com_path.start.heading == pytest.approx(math.radians(30))
    moved = dataclasses.replace(spec.com_path.start, x=-0.7)        # not converted again
    assert moved.heading == spec.com_path.start.heading
    assert Waypoint(0.0, 2.5).heading == 2.5                        # as given, unchecked
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.robot.mass = 1.0


@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_double_support_loads_writes_out_and_meets_the_schema(double_support):
    raw = edited("gait.double_support", double_support)
    problem = load_problem(raw)
    assert problem.gait.double_support == double_support
    again = problem.to_dict()
    assert again["gait"]["double_support"] == double_support
    assert load_problem(again) == problem
    jsonschema.Draft202012Validator(spec_schema()).validate(again)


def test_double_support_needs_the_exact_phase_curves():
    raw = edited("gait.double_support", 0.1)
    raw["solver"]["phase"] = "perturbation"
    with pytest.raises(SpecError, match="solver.phase: perturbation knows the instant switch"):
        load_problem(raw)
    raw["gait"]["double_support"] = 0.0
    assert load_problem(raw).solver.phase == "perturbation"
