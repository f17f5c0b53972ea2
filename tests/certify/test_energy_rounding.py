"""The step_cost check far from the origin: a short step's S is ill-conditioned in the
positions, which are rounded to about 1e-10 m at 1e6 m; the tolerance adds that rounding's
bound (``s_rounding``), negligible near the origin, and the check still catches a wrong cost."""

from __future__ import annotations

import copy
import json
import warnings

import pytest

import planner
from planner.problems import resolve_spec


def moved(data: dict, dx: float) -> dict:
    """The spec mapping moved by ``dx`` in x."""
    d = copy.deepcopy(data)
    d["terrain"]["points"] = [[x + dx, z] for x, z in d["terrain"]["points"]]
    d["terrain"]["no_step"] = [[a + dx, b + dx] for a, b in d["terrain"].get("no_step", [])]
    for w in [d["com_path"]["start"]] + d["com_path"]["waypoints"]:
        w["x"] += dx
    d["gait"]["first_foot"] += dx
    d["gait"]["goal_x"] += dx
    return d


def plan_at(dx: float, duration: float):
    raw = planner.load_problem(resolve_spec("step_up")).to_dict()
    raw["gait"]["double_support"] = duration
    raw["solver"].update({"foot_search": "grid", "planner": "greedy"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return planner.solve(planner.load_problem(moved(raw, dx)))


@pytest.mark.parametrize("duration", [0.1, 0.0])
def test_short_steps_far_from_the_origin_are_certified(duration):
    near, far = plan_at(0.0, duration), plan_at(997_000.0, duration)
    assert [s.length for s in near.steps] == pytest.approx([s.length for s in far.steps], abs=1e-6)
    assert far.total_cost == pytest.approx(near.total_cost, rel=1e-6)
    c_near = near.verify().verification["checks"]["step_cost"]
    report = far.verify().verification
    c_far = report["checks"]["step_cost"]
    assert report["ok"] and c_far["ok"] and c_near["ok"]
    # the rounding's share: tiny near the origin, and grows with the distance
    assert c_near["s_rounding"] <= 1e-3 * c_near["tolerance"]
    assert c_far["s_rounding"] > 1e4 * c_near["s_rounding"]
    # still far below a wrong cost: one step's cost 1 % off fails
    data = json.loads(far.to_json())
    data.pop("verification", None)
    step = max(range(len(data["steps"])), key=lambda j: data["steps"][j]["cost"])
    data["steps"][step]["cost"] *= 1.01
    bad = planner.Plan.from_dict(data).verify().verification["checks"]["step_cost"]
    assert not bad["ok"] and bad["field"] == f"steps[{step}].cost"
