"""The point robot on terrains nothing was tuned on: a bumpy ground and a 36-step rough one
(issue targets: completed, CoM error <= 5 mm, foothold error <= 10 mm, slip <= 3 mm)."""

from __future__ import annotations

import pytest

import planner

#: Generated terrains: (name, generator keys, goal x, solver).
BUMPY = {"generator": "rough", "x_range": [-1.0, 4.0], "spacing": 0.25, "amplitude": 0.05,
         "seed": 3}
ROUGH36 = {"generator": "rough", "x_range": [-1.0, 16.0], "spacing": 0.10, "amplitude": 0.03,
           "seed": 11}


def spec(name, terrain, goal_x, end_x, solver=None):
    out = {"name": name, "terrain": terrain,
           "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
           "com_path": {"start": {"x": -0.8, "z": 0.98, "heading": 0},
                        "waypoints": [{"x": end_x, "heading": 0}]},
           "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": goal_x}}
    if solver:
        out["solver"] = solver
    return out


def check(result, steps=None):
    assert result.completed, result.reason
    assert result.com_error["max"] <= 5e-3
    assert result.foothold_error["max"] <= 10e-3
    assert result.slip["max"] <= 3e-3
    if steps is not None:
        assert result.plan_info["steps"] == steps


def test_bumpy_ground():
    plan = planner.solve(planner.load_problem(spec("bumpy", BUMPY, 2.8, 3.5)))
    check(planner.simulate(plan))


@pytest.mark.slow
def test_36_step_rough_ground():
    data = spec("rough36", ROUGH36, 13.4, 15.5,
                {"planner": "greedy", "foot_search": "grid", "grid_step": 0.01})
    # The default 0.1 s of double support lifts the trailing leg off later, more inclined: on
    # this ground's ~25 degree facets friction 0.7 refuses the steps long enough for the 0.2 s
    # swing (step 1: >= 0.25 m) and the shorter ones swing < 0.2 s; 0.8 leaves both.
    data["robot"]["friction"] = 0.8
    plan = planner.solve(planner.load_problem(data))
    check(planner.simulate(plan), steps=36)
