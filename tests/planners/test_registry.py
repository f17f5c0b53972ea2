"""The planner registry and planner.solve: names, a user's planner and its Context, failures
with a partial plan, and a caller's own CoM path."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import planner
import planner.planners as planners
from planner.errors import InfeasibleError, PlannerError
from planner.geometry.hermite import HermiteSegment
from planner.geometry.path import ComPath
from planner.planners.base import (PLANNERS, Planner, UnknownPlannerError, get_planner,
                                   register_planner)
from planner.planners.common import Context
from planner.planners.greedy import GreedyPlanner
from planner.results.plan import Plan
from planner.problems import PROBLEMS_DIR
from planner.step.model import StepModel


@pytest.fixture
def flat():
    """The shipped flat problem, searched on the grid alone (no NLP to build)."""
    problem = planner.load_problem(PROBLEMS_DIR / "flat.yaml")
    return replace(problem, solver=replace(problem.solver, foot_search="grid"))


@pytest.fixture
def registered():
    """``registered(cls)``: register a planner class for one test, removed afterwards."""
    added = []

    def add(cls):
        assert cls.name not in PLANNERS
        added.append(cls.name)
        return register_planner(cls)

    yield add
    for name in added:
        PLANNERS.pop(name, None)


@pytest.fixture
def recorder(registered):
    """``recorder(name)``: register a planner that plans no step and keeps the Context it was
    given in the returned dict, under ``"ctx"``."""
    def make(planner_name):
        seen = {}

        @registered
        class Recorder(Planner):
            name = planner_name
            uses_foothold_nlp = False

            def plan(self, ctx):
                seen["ctx"] = ctx
                return ctx.plan("ok")

        return seen
    return make


def straight_path(x0=-0.8, x1=2.2, z=0.95) -> ComPath:
    p0, p1 = np.array([x0, z]), np.array([x1, z])
    return ComPath((HermiteSegment.make(p0, p1, p1 - p0, p1 - p0),))


def test_greedy_is_registered():
    assert PLANNERS["greedy"] is GreedyPlanner
    assert planners.PLANNERS is PLANNERS
    assert isinstance(get_planner("greedy"), GreedyPlanner)


def test_unknown_planner_names_the_known_ones(flat, monkeypatch):
    def no_path(*args, **kwargs):
        raise AssertionError("the CoM path is planned before the planner name is checked")

    monkeypatch.setattr(planners, "plan_path", no_path)
    with pytest.raises(UnknownPlannerError) as info:
        planner.solve(flat, planner="nope")
    assert isinstance(info.value, PlannerError) and isinstance(info.value, ValueError)
    message = str(info.value)
    assert "'nope'" in message
    for name in PLANNERS:
        assert name in message


def test_a_registered_planner_is_called_with_a_context(flat, recorder):
    seen = recorder("recorder")

    plan = planner.solve(replace(flat, solver=replace(flat.solver, foot_search="nlp")),
                         planner="recorder")
    ctx = seen["ctx"]
    assert isinstance(ctx, Context)
    assert ctx.problem.name == "flat" and ctx.planner == "recorder"
    assert isinstance(ctx.path, ComPath) and ctx.path_plan is not None
    assert isinstance(ctx.model, StepModel)
    assert ctx.model.step_length == tuple(flat.robot.step_length)
    assert ctx.nlp is None                     # it asked for no foothold NLP
    assert isinstance(plan, Plan) and plan.status == "ok" and plan.steps == ()
    assert plan.planner == "recorder"
    assert plan.to_dict()["planner"] == "recorder"
    assert "path" in plan.timings and "total" in plan.timings


def test_a_failing_planner_gives_the_partial_plan(flat, registered):
    @registered
    class Refuser(Planner):
        name = "refuser"
        uses_foothold_nlp = False

        def plan(self, ctx):
            raise ctx.fail("no footholds today", step=1)

    with pytest.raises(InfeasibleError, match="no footholds today") as info:
        planner.solve(flat, planner="refuser")
    err = info.value
    assert err.step == 1
    partial = err.partial
    assert isinstance(partial, Plan)
    assert partial.status == "infeasible" and partial.message == "no footholds today"
    assert partial.steps == () and partial.planner == "refuser"
    np.testing.assert_allclose(partial.footholds, [[flat.gait.first_foot, 0.0]])
    partial.to_json()                          # serialises (no NaN)


def test_solve_uses_the_callers_path(flat, recorder, monkeypatch):
    def no_path(*args, **kwargs):
        raise AssertionError("a CoM path was planned although one was given")

    monkeypatch.setattr(planners, "plan_path", no_path)
    mine = straight_path()
    seen = recorder("path_recorder")

    planner.solve(flat, path_plan=mine, planner="path_recorder")
    assert seen["ctx"].path is mine and seen["ctx"].path_plan is None
    # the greedy planner plans its footholds on it too
    plan = planner.solve(flat, path_plan=mine)
    assert plan.status == "ok" and plan.path is mine
    assert plan.footholds[-1, 0] >= flat.gait.goal_x - 1e-12
    for step in plan.steps:
        assert step.transition.z == pytest.approx(0.95, abs=1e-12)   # on the given line
