"""The phase-indexed point robot on terrains nothing was tuned on, with gait.double_support 0
and 0.1: a bumpy ground and a 36-step rough one complete within the point robot's targets (CoM error
<= 5 mm, foothold error <= 10 mm, slip <= 3 mm), nominal runs replan nothing, and the apex
speed stays within the trigger's 2 % of the plan's."""

from __future__ import annotations

import pytest

import planner

BUMPY = {"generator": "rough", "x_range": [-1.0, 4.0], "spacing": 0.25, "amplitude": 0.05,
         "seed": 3}
ROUGH36 = {"generator": "rough", "x_range": [-1.0, 16.0], "spacing": 0.10, "amplitude": 0.03,
           "seed": 11}


def _spec(terrain, goal_x, end_x, double_support, solver=None):
    out = {"terrain": terrain,
           "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
           "com_path": {"start": {"x": -0.8, "z": 0.98, "heading": 0},
                        "waypoints": [{"x": end_x, "heading": 0}]},
           "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": goal_x,
                    "double_support": double_support}}
    if solver:
        out["solver"] = solver
    return out


def _check(plan):
    result = planner.simulate(plan)
    assert result.completed, result.reason
    assert result.com_error["max"] <= 5e-3
    assert result.foothold_error["max"] <= 10e-3
    assert result.slip["max"] <= 3e-3
    data = result.to_dict()
    assert data["replans"] == []
    planned = [plan.apex_velocity] + [s.v_front for s in plan.steps]
    for apex in data["apexes"]:
        assert abs(apex["xd"] / planned[apex["stance"]] - 1.0) <= 0.02, apex
    return result


@pytest.mark.filterwarnings("ignore:gait.double_support")
@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_bumpy_ground(double_support):
    plan = planner.solve(planner.load_problem(_spec(BUMPY, 2.8, 3.5, double_support)))
    _check(plan)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:gait.double_support")
@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_36_step_rough_ground(double_support):
    data = _spec(ROUGH36, 13.4, 15.5, double_support,
                 {"planner": "greedy", "foot_search": "grid", "grid_step": 0.01})
    if double_support:
        # With 0.1 s of double support the trailing leg lifts off later, more inclined: on this
        # ground's ~25 degree facets friction 0.7 refuses the steps long enough for the 0.2 s
        # swing (step 1: >= 0.25 m), the shorter ones swing < 0.2 s; 0.8 leaves both.
        data["robot"]["friction"] = 0.8
    plan = planner.solve(planner.load_problem(data))
    assert len(plan.steps) >= 36
    _check(plan)
