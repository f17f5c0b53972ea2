"""The shortest swing (``gait.min_swing_time``, docs/min_swing.md): with double support every
stance keeps one foot alone on the ground long enough for the other to swing, read off the
plan's contact schedule; without double support nothing changes; a value no step meets is
infeasible naming the field."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import yaml

import planner
from planner.planners.common import search_terrain, step_model
from planner.problems import shipped_problems
from planner.spec.model import DEFAULT_MIN_SWING_TIME
from planner.step.landscape import cost_landscape

from .test_dp import BUMP, bump_path, problem_of

SHIPPED = [name for name in shipped_problems() if name != "infeasible_corridor"]


def load(name: str, **gait):
    spec = yaml.safe_load(shipped_problems()[name].read_text())
    spec["gait"] = {**spec["gait"], **gait}
    return planner.load_problem(spec)


def single_supports(doc: dict) -> list[float]:
    """Each inner stance's time with its foot alone on the ground [s], from plan.json's
    contact schedule: from the previous foot's lift-off to the next foot's touchdown."""
    c = doc["contacts"]
    return [c[k + 1]["touchdown"] - c[k - 1]["liftoff"] for k in range(1, len(c) - 1)]


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.filterwarnings("ignore:gait.double_support > 0:RuntimeWarning")
def test_every_shipped_problem_keeps_the_default_swing_at_0_1_s(name):
    problem = load(name, double_support=0.1)
    assert problem.gait.min_swing_time is None
    assert problem.gait.swing_time_floor == DEFAULT_MIN_SWING_TIME
    plan = planner.solve(problem)
    assert plan.status == "ok" and plan.steps
    doc = plan.to_dict()
    swings = single_supports(doc)
    assert swings and min(swings) >= DEFAULT_MIN_SWING_TIME - 1e-9
    # the schedule alternates: each double support lasts the spec's 0.1 s
    for s in doc["steps"]:
        ds = s["double_support"]
        assert ds["t_lo"] - ds["t_td"] == pytest.approx(0.1, abs=1e-9)
    assert planner.verify_plan(plan)["ok"]


def test_without_double_support_the_limit_is_off():
    """gait.double_support 0: the automatic value is 0, and a model with a shortest swing
    gives the same landscape to the bit (the instant switch's code path)."""
    problem = problem_of(BUMP, gait={"double_support": 0.0})
    assert problem.gait.swing_time_floor == 0.0
    model = step_model(problem)
    assert model.min_swing_time == 0.0
    path = bump_path().path
    terrain = search_terrain(problem, path)
    xs = terrain.candidates(0.01, -0.6 + 0.15, -0.6 + 0.35)
    feet = np.column_stack([xs, terrain.height(xs)])
    a = cost_landscape(path, [-0.6, 0.0], feet, 1.0, 1.0, model)
    b = cost_landscape(path, [-0.6, 0.0], feet, 1.0, 1.0, replace(model, min_swing_time=0.5))
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_allclose(a.cost, b.cost, rtol=0, atol=1e-12)
    assert a.feasible.any()


def test_a_shortest_swing_without_double_support_is_a_spec_error():
    with pytest.raises(planner.SpecError, match="gait.min_swing_time"):
        problem_of(BUMP, gait={"double_support": 0.0, "min_swing_time": 0.3})


@pytest.mark.parametrize("value", [-0.1, float("nan"), "fast"])
def test_a_bad_value_is_a_spec_error(value):
    with pytest.raises(planner.SpecError, match="gait.min_swing_time"):
        problem_of(BUMP, gait={"double_support": 0.1, "min_swing_time": value})


def _halves(doc: dict) -> list[float]:
    """Each step's two halves [s]: its back apex to the touchdown, the lift-off to its front
    apex (plan.json's apex times and double supports)."""
    c, out = doc["contacts"], []
    for k, s in enumerate(doc["steps"]):
        ds = s["double_support"]
        out += [ds["t_td"] - c[k]["apex_time"], c[k + 1]["apex_time"] - ds["t_lo"]]
    return out


@pytest.mark.parametrize("name", ["greedy", "dp"])
def test_a_limit_the_plan_already_meets_changes_nothing(name):
    """A shortest swing just under the unlimited plan's shortest half-swing (x2) leaves its
    steps feasible, so the optimum (each step's for greedy, the sequence's for dp) is the
    same: footholds identical to 1e-12; one above it moves them and holds."""
    spec = {"double_support": 0.1, "goal_x": 0.8}
    free = planner.solve(problem_of(BUMP, gait={**spec, "min_swing_time": 0}),
                         path_plan=bump_path(), planner=name)
    doc = free.to_dict()
    short = 2 * min(_halves(doc))
    same = planner.solve(problem_of(BUMP, gait={**spec, "min_swing_time": 0.999 * short}),
                         path_plan=bump_path(), planner=name)
    assert len(same.steps) == len(free.steps)
    np.testing.assert_allclose([s.front for s in same.steps], [s.front for s in free.steps],
                               rtol=0, atol=1e-12)
    # above the shortest swing the plan actually had: the limit binds and holds
    bound = 1.2 * min(single_supports(doc))
    moved = planner.solve(problem_of(BUMP, gait={**spec, "min_swing_time": bound}),
                          path_plan=bump_path(), planner=name)
    assert moved.status == "ok"
    assert min(single_supports(moved.to_dict())) >= bound - 1e-9
    assert [s.front for s in moved.steps] != [s.front for s in free.steps]


def test_a_swing_no_step_meets_exits_3_naming_the_field(tmp_path):
    out = subprocess.run([sys.executable, "-m", "planner", "solve", "flat", "--set",
                          "gait.double_support=0.1", "--set", "gait.min_swing_time=2",
                          "--no-figures", "--quiet", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert out.returncode == 3, out.stderr
    text = out.stdout + out.stderr
    assert "gait.min_swing_time" in text
    # the largest value found for the failing step is feasible on that step
    found = float(text.split("largest gait.min_swing_time found feasible")[1]
                  .split(" is ")[1].split(" s")[0])
    assert 0 < found < 2
    first = load("flat").gait.first_foot
    problem = load("flat", double_support=0.1, min_swing_time=0.99 * found, max_steps=1,
                   goal_x=first + 0.2)
    assert planner.solve(problem).steps


@pytest.mark.filterwarnings("ignore:gait.double_support > 0:RuntimeWarning")
def test_a_velocity_range_and_a_replan_keep_the_swing():
    """greedy choosing each apex velocity in a range, and a replan from the plan's second
    stance at 10% more speed: every single support still lasts the automatic 0.2 s."""
    problem = load("step_up", double_support=0.1, apex_velocity=[0.8, 1.2])
    plan = planner.solve(problem, planner="greedy")
    assert plan.status == "ok"
    assert len({round(float(v), 6) for s in plan.steps for v in (s.v_back, s.v_front)}) > 1
    assert min(single_supports(plan.to_dict())) >= DEFAULT_MIN_SWING_TIME - 1e-9
    fixed = planner.solve(load("step_up", double_support=0.1), planner="greedy")
    x = float(fixed.footholds[1, 0])
    new = planner.replan(fixed, 1, x, 1.1 * float(fixed.steps[1].v_back))
    assert new.steps
    assert min(single_supports(new.to_dict())) >= DEFAULT_MIN_SWING_TIME - 1e-9
