"""An apex velocity range: the spec keys, the greedy planner's per-step choice of velocity, and
the certificate's checks of the range, the velocity change, the pins and the transition window."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import planner
from planner.certify.certificate import failure_lines
from planner.spec.model import DEFAULT_MAX_VELOCITY_CHANGE, DEFAULT_TRANSITION_WINDOW
from planner.problems import resolve_spec


def ranged(name: str = "paper_fig5a", **gait) -> planner.Problem:
    """A shipped problem with an apex velocity range (coarse grid search: quick)."""
    raw = planner.load_problem(resolve_spec(name)).to_dict()
    raw["gait"].update({"apex_velocity": [0.7, 1.3], **gait})
    raw["solver"].update({"foot_search": "grid", "grid_step": 0.02, "velocity_levels": 5})
    return planner.load_problem(raw)


def solve(problem, planner_name: str = "greedy") -> planner.Plan:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return planner.solve(problem, planner=planner_name)


def velocities(plan) -> np.ndarray:
    return np.array([plan.steps[0].v_back] + [s.v_front for s in plan.steps])


def fractions(plan) -> np.ndarray:
    return np.array([(s.transition.x - s.back[0]) / (s.front[0] - s.back[0])
                     for s in plan.steps])


# -- the spec ---------------------------------------------------------------------------------------
def test_a_range_gets_the_documented_defaults():
    gait = ranged().gait
    assert gait.velocity_range == (0.7, 1.3)
    assert gait.max_velocity_change == DEFAULT_MAX_VELOCITY_CHANGE == 0.15
    assert gait.transition_bounds == DEFAULT_TRANSITION_WINDOW == (0.3, 0.7)
    assert gait.max_apex_velocity == 1.3
    with pytest.raises(ValueError, match="range"):
        gait.apex_velocity_at(0)
    # a constant velocity has no transition window unless one is given
    constant = planner.load_problem(resolve_spec("paper_fig5a")).gait
    assert constant.velocity_range is None and constant.transition_bounds is None
    assert planner.load_problem(ranged().to_dict()) == ranged()


@pytest.mark.parametrize("gait, field", [
    ({"apex_velocity": [1.3, 0.7]}, "gait.apex_velocity"),
    ({"apex_velocity": [0.7]}, "gait.apex_velocity"),
    ({"start_velocity": 1.5}, "gait.start_velocity"),
    ({"end_velocity": 0.5}, "gait.end_velocity"),
    ({"transition_window": [0.6, 0.4]}, "gait.transition_window"),
    ({"transition_window": [0.2, 1.2]}, "gait.transition_window"),
    ({"max_velocity_change": -0.1}, "gait.max_velocity_change"),
    ({"step_weight": -1}, "gait.step_weight"),
    ({"apex_velocities": [1.0, 1.1]}, "gait.apex_velocities"),
])
def test_bad_gait_keys_name_the_field(gait, field):
    raw = ranged().to_dict()
    raw["gait"].update(gait)
    with pytest.raises(planner.SpecError) as info:
        planner.load_problem(raw)
    assert info.value.field == field


def test_pins_need_a_range():
    raw = planner.load_problem(resolve_spec("flat")).to_dict()
    raw["gait"]["start_velocity"] = 1.0
    with pytest.raises(planner.SpecError) as info:
        planner.load_problem(raw)
    assert info.value.field == "gait.start_velocity" and "range" in str(info.value)


def test_an_unknown_planner_in_the_spec_is_bad_input():
    raw = planner.load_problem(resolve_spec("flat")).to_dict()
    raw["solver"]["planner"] = "astar"
    problem = planner.load_problem(raw)
    with pytest.raises(planner.SpecError) as info:
        planner.solve(problem)
    assert info.value.field == "solver.planner" and "greedy" in str(info.value)


# -- the greedy planner over a range ---------------------------------------------------------------
def test_greedy_chooses_velocities_inside_the_rules():
    problem = ranged(start_velocity=1.0, end_velocity=1.0)
    plan = solve(problem)
    assert plan.ok
    v = velocities(plan)
    levels = np.linspace(0.7, 1.3, 5)
    assert v[0] == 1.0 and v[-1] == 1.0
    assert np.all(np.min(np.abs(v[1:-1, None] - levels[None, :]), axis=1) < 1e-12)
    assert np.all(np.abs(np.diff(v)) <= 0.15 + 1e-12)
    f = fractions(plan)
    assert np.all((f >= 0.3 - 1e-9) & (f <= 0.7 + 1e-9))
    assert plan.apex_velocity == v[0]
    report = planner.verify_plan(plan)
    assert report["ok"], failure_lines(report)


def test_a_free_velocity_lowers_the_greedy_total():
    raw = ranged().to_dict()
    raw["gait"]["apex_velocity"] = 1.0
    fixed = solve(planner.load_problem(raw))
    free = solve(ranged(start_velocity=1.0))
    assert free.total_cost < fixed.total_cost


# -- the certificate over a range ------------------------------------------------------------------
@pytest.fixture(scope="module")
def ranged_plan_json():
    return json.loads(solve(ranged(start_velocity=1.0, end_velocity=1.0)).to_json())


@pytest.mark.parametrize("edit, check", [
    (lambda d: (d["steps"][3]["apex_velocity"].__setitem__(1, 1.31),
                d["steps"][4]["apex_velocity"].__setitem__(0, 1.31)), "gait_apex_velocity"),
    (lambda d: (d["steps"][3]["apex_velocity"].__setitem__(1, 0.7),
                d["steps"][4]["apex_velocity"].__setitem__(0, 0.7)), "velocity_change"),
    (lambda d: d["spec"]["gait"].update(start_velocity=1.15), "velocity_pins"),
    (lambda d: d["spec"]["gait"].update(transition_window=[0.45, 0.55]), "transition_window"),
])
def test_the_certificate_checks_the_range(ranged_plan_json, edit, check):
    data = json.loads(json.dumps(ranged_plan_json))
    edit(data)
    report = planner.Plan.from_dict(data).verify().verification
    assert not report["ok"] and not report["checks"][check]["ok"], failure_lines(report)
