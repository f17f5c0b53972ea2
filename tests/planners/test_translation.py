"""A problem moved by about 1e6 m in x or z plans the same footholds relative to its start (1e-6 m)
and the same total cost (1e-6 relative), and its plan passes its certificate where it lies."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

import planner
from planner.errors import InfeasibleError
from planner.planners import relative
from planner.results.uncertified import certified_or_infeasible


def moved(data: dict, dx: float, dz: float) -> dict:
    """The spec mapping moved by (dx, dz), written out independently of planner.relative."""
    d = copy.deepcopy(data)
    d["terrain"]["points"] = [[x + dx, z + dz] for x, z in d["terrain"]["points"]]
    d["terrain"]["no_step"] = [[a + dx, b + dx] for a, b in d["terrain"].get("no_step", [])]
    for w in [d["com_path"]["start"]] + d["com_path"]["waypoints"]:
        w["x"] += dx
        if w.get("z") is not None:
            w["z"] += dz
    d["gait"]["first_foot"] += dx
    d["gait"]["goal_x"] += dx
    return d


BUMPY = """\
terrain: {points: [[-1.0, 0.0], [-0.2, 0.0], [-0.15, 0.05], [0.3, 0.05], [0.35, 0.0],
                   [2.0, 0.0]], no_step: [[0.0, 0.1]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 1.0, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.6}
solver: {foot_search: grid, grid_step: 0.01, planner: greedy}
"""


@pytest.fixture(scope="module")
def base():
    return planner.load_problem(yaml.safe_load(BUMPY)).to_dict()


#: (coordinates are held within +-1e6 m: the spec's MAX_MAGNITUDE)
@pytest.mark.parametrize("dx, dz", [(997_000.0, 0.0), (0.0, 997_000.0), (-997_000.0, -997_000.0)])
@pytest.mark.parametrize("name", ["greedy", "dp"])
def test_moved_problem_plans_the_same_relative_plan(base, dx, dz, name):
    ref = planner.solve(planner.load_problem(base), planner=name)
    far = planner.solve(planner.load_problem(moved(base, dx, dz)), planner=name)
    assert far.ok and ref.ok and len(far.steps) == len(ref.steps) > 2
    np.testing.assert_allclose(far.footholds - [dx, dz], ref.footholds, rtol=0, atol=1e-6)
    assert far.total_cost == pytest.approx(ref.total_cost, rel=1e-6, abs=1e-12)
    xs = np.array([s.transition.x for s in far.steps]) - dx
    np.testing.assert_allclose(xs, [s.transition.x for s in ref.steps], rtol=0, atol=1e-6)
    # the plan lies where the problem is, and holds its certificate there
    given = planner.load_problem(moved(base, dx, dz)).to_dict()
    assert {**far.problem.to_dict(), "solver": None} == {**given, "solver": None}
    assert far.path.x_breaks[0] == pytest.approx(base["com_path"]["start"]["x"] + dx, abs=1e-6)
    checked = certified_or_infeasible(far)
    assert checked.ok, checked.message


def test_near_problems_are_planned_as_given(base, monkeypatch):
    """Within FAR of the origin nothing is moved (the plans stay bit for bit)."""
    monkeypatch.setattr(relative, "moved_problem", lambda *a: pytest.fail("moved"))
    planner.solve(planner.load_problem(moved(base, 0.9 * relative.FAR, 0.0)))


def test_an_infeasible_far_problem_keeps_its_partial_plan_where_it_lies(base):
    data = moved(base, 997_000.0, 0.0)
    data["robot"]["step_length"] = [0.05, 0.08]
    data["gait"]["max_steps"] = 100
    data["gait"]["double_support"] = 0     # steps this short hold no 0.1 s double support
    data["terrain"]["no_step"] = [[997_000.0, 997_000.3]]
    with pytest.raises(InfeasibleError) as info:
        planner.solve(planner.load_problem(data))
    partial = info.value.partial
    assert partial is not None and partial.steps
    assert abs(partial.footholds[:, 0] - 997_000.0).max() < 5.0       # moved back
    assert "relative to the start x=" in str(info.value)


@pytest.mark.slow
def test_issue_case_step_up_moved_997_km(shipped_plan):
    """The issue's case: step_up under its default planner, moved by 997,000 m in x."""
    ref = shipped_plan("step_up")
    far = planner.solve(planner.load_problem(moved(ref.problem.to_dict(), 997_000.0, 0.0)))
    assert far.total_cost == pytest.approx(ref.total_cost, rel=1e-6)
    np.testing.assert_allclose(far.footholds - [997_000.0, 0.0], ref.footholds, rtol=0,
                               atol=1e-6)
    assert certified_or_infeasible(far).ok
