"""plan.json conversion (planner.results.serialize): exact round trips of typed records and
plans, NaN as null, the reproducible form, and the types the records keep."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

import planner
from planner.results.plan import Plan
from planner.results.records import (GridSummary, LandscapeSummary, NlpSummary, StepRecord,
                                     TransitionState)
from planner.results.serialize import (plan_to_dict, step_from_dict, step_to_dict,
                                       zero_timings)
from planner.problems import PROBLEMS_DIR
from planner.step.landscape import cost_landscape
from planner.step.model import StepModel

#: A shipped problem that plans in a fraction of a second, with grid, NLP and landscape records.
NAME = "gap"


@lru_cache(maxsize=None)
def greedy_plan():
    """NAME by the greedy loop with the instant switch, so that every step carries every record
    (the foothold NLP's too: it knows no double support)."""
    problem = planner.load_problem(PROBLEMS_DIR / f"{NAME}.yaml")
    return planner.solve(replace(problem, gait=replace(problem.gait, double_support=0.0)),
                         planner="greedy")


def timing_values(obj, timing=False):
    """Every number under a key ``seconds`` or ``*_seconds`` (at any depth)."""
    if isinstance(obj, dict):
        return [v for k, x in obj.items()
                for v in timing_values(x, timing or k == "seconds" or k.endswith("_seconds"))]
    if isinstance(obj, list):
        return [v for x in obj for v in timing_values(x, timing)]
    return [obj] if timing and isinstance(obj, (int, float)) and not isinstance(obj, bool) else []


def without_timings(obj, timing=False):
    """``obj`` with every timing replaced by a marker, and no ``timings`` block."""
    if isinstance(obj, dict):
        return {k: without_timings(x, timing or k == "seconds" or k.endswith("_seconds"))
                for k, x in obj.items() if k != "timings"}
    if isinstance(obj, list):
        return [without_timings(x, timing) for x in obj]
    return "T" if timing and isinstance(obj, (int, float)) and not isinstance(obj, bool) else obj


# -- step records -----------------------------------------------------------------------------
def test_every_step_round_trips_exactly():
    plan = greedy_plan()
    for step in plan.steps:
        d = step_to_dict(step)
        json.dumps(d, allow_nan=False)
        again = step_from_dict(json.loads(json.dumps(d)))
        assert step_to_dict(again) == d
        assert again.index == step.index and again.cost == step.cost
        np.testing.assert_array_equal(again.back, step.back)
        np.testing.assert_array_equal(again.front, step.front)
        assert again.transition == step.transition
        assert again.v_back == step.v_back and again.v_front == step.v_front
        np.testing.assert_array_equal(again.grid.to, step.grid.to)
        assert again.nlp.statuses == step.nlp.statuses and again.nlp.used == step.nlp.used
        np.testing.assert_array_equal(again.landscape.cost, step.landscape.cost)   # NaN too
        np.testing.assert_array_equal(again.landscape.reason, step.landscape.reason)


def test_nan_landscape_costs_are_null_and_back_to_nan(two_piece_path):
    """A step of the plan with the landscape of a grid mixing feasible and infeasible feet."""
    xs = np.linspace(-0.3, 1.8, 43)
    feet = np.stack([xs, 0.05 * np.sin(7 * xs)], axis=1)
    model = StepModel(step_length=(0.2, 1.0), leg_length=1.25, friction=0.6)
    land = LandscapeSummary.of(cost_landscape(two_piece_path, (0.0, 0.0), feet, 1.0, 1.0, model))
    assert np.isnan(land.cost).any() and np.isfinite(land.cost).any()
    for step in (replace(s, landscape=land) for s in greedy_plan().steps[:2]):
        d = step_to_dict(step)
        nan = np.isnan(step.landscape.cost)
        costs = d["landscape"]["cost"]
        assert [c is None for c in costs] == nan.tolist()
        assert all(isinstance(c, float) for c in costs if c is not None)
        assert all(r != 0 for r, n in zip(d["landscape"]["reason"], nan) if n)
        back = step_from_dict(d).landscape.cost
        assert np.isnan(back).tolist() == nan.tolist()


def test_a_minimal_step_round_trips():
    """Without grid, NLP and landscape (a step a user's planner records), with warnings."""
    step = StepRecord(3, [0.1, 0.0], [0.4, 0.05], 1.25, TransitionState(0.2, 1.0, 0.9, 0.01, 0.3,
                                                                        0.2),
                      1.0, 1.1, warnings=("careful",))
    d = step_to_dict(step)
    assert d == {"index": 3, "from": [0.1, 0.0], "to": [0.4, 0.05], "cost": 1.25,
                 "transition": {"x": 0.2, "z": 1.0, "xdot": 0.9, "zdot": 0.01, "t_back": 0.3,
                                "t_front": 0.2},
                 "apex_velocity": [1.0, 1.1], "warnings": ["careful"]}
    again = step_from_dict(d)
    assert again.grid is None and again.nlp is None and again.landscape is None
    assert again.warnings == ("careful",) and step_to_dict(again) == d


def test_landscape_summary_with_nan_by_hand():
    land = LandscapeSummary([0.1, 0.2, 0.3], [0.0, 0.01, 0.02], [1.5, np.nan, 0.5], [0, 21, 0])
    step = StepRecord(1, [0, 0], [0.3, 0.02], 0.5, TransitionState(0.1, 1, 1, 0, 0.1, 0.1), 1, 1,
                      landscape=land)
    d = step_to_dict(step)
    assert d["landscape"] == {"x": [0.1, 0.2, 0.3], "z": [0.0, 0.01, 0.02],
                              "cost": [1.5, None, 0.5], "reason": [0, 21, 0]}
    back = step_from_dict(json.loads(json.dumps(d, allow_nan=False))).landscape
    assert back.cost[0] == 1.5 and math.isnan(back.cost[1]) and back.cost[2] == 0.5
    assert back.reason.dtype.kind == "i" and back.reason.tolist() == [0, 21, 0]


# -- plans -------------------------------------------------------------------------------------
def test_plan_round_trips_exactly():
    plan = greedy_plan()
    data = plan_to_dict(plan)
    assert data == plan.to_dict()
    again = Plan.from_dict(json.loads(json.dumps(data, allow_nan=False)))
    assert again.to_json() == plan.to_json()
    assert again.to_json(reproducible=True) == plan.to_json(reproducible=True)
    assert again.name == plan.name and again.status == plan.status
    assert again.problem == plan.problem
    np.testing.assert_array_equal(again.footholds, plan.footholds)
    assert again.total_cost == plan.total_cost


def test_reproducible_output_zeroes_every_timing():
    plan = greedy_plan()
    full, rep = plan.to_dict(), plan.to_dict(reproducible=True)
    assert "timings" in full and full["timings"]
    assert "timings" not in rep
    zeros = timing_values(rep)
    assert len(zeros) == len(timing_values(full)) >= 2 * len(plan.steps) + 1
    assert all(v == 0.0 for v in zeros)
    assert any(v > 0.0 for v in timing_values(full))
    # everything else is unchanged
    assert without_timings(rep) == without_timings(full)
    # and the text is stable: the same plan gives the same bytes
    assert plan.to_json(reproducible=True) == Plan.from_dict(rep).to_json(reproducible=True)


def test_zero_timings_by_hand():
    data = {"seconds": 2.5, "solve_seconds": 3, "n_seconds_total": 4.0, "flag_seconds": True,
            "nested": {"seconds": [1.0, 2.0], "count": 7, "a": {"warm_seconds": 0.1}},
            "list": [{"seconds": 9.0, "value": 1.5}], "name": "seconds"}
    assert zero_timings(data) == {
        "seconds": 0.0, "solve_seconds": 0.0, "n_seconds_total": 4.0, "flag_seconds": True,
        "nested": {"seconds": [0.0, 0.0], "count": 7, "a": {"warm_seconds": 0.0}},
        "list": [{"seconds": 0.0, "value": 1.5}], "name": "seconds"}
    assert data["seconds"] == 2.5          # a copy: the input is left alone


# -- the records are typed ---------------------------------------------------------------------
def check_types(step: StepRecord):
    assert isinstance(step, StepRecord)
    assert isinstance(step.transition, TransitionState)
    assert isinstance(step.grid, GridSummary)
    assert isinstance(step.nlp, NlpSummary)
    assert isinstance(step.landscape, LandscapeSummary)
    assert isinstance(step.nlp.statuses, tuple) and isinstance(step.warnings, tuple)
    for arr in (step.back, step.front, step.grid.to, step.nlp.to):
        assert isinstance(arr, np.ndarray) and arr.shape == (2,) and arr.dtype == float
        assert not arr.flags.writeable
    for arr in (step.landscape.x, step.landscape.z, step.landscape.cost):
        assert arr.dtype == float and not arr.flags.writeable
    assert step.landscape.reason.dtype.kind == "i"
    assert len(step.landscape) == step.grid.evaluated
    assert step.length == pytest.approx(step.front[0] - step.back[0], abs=0)


def test_records_are_typed_before_and_after_json():
    plan = greedy_plan()
    again = Plan.from_dict(json.loads(plan.to_json()))
    for step, back in zip(plan.steps, again.steps):
        check_types(step)
        check_types(back)
    assert isinstance(again.steps, tuple)
    with pytest.raises(ValueError):
        plan.steps[0].front[0] = 1.0        # read-only
