"""The dp search's fast evaluation against the plain one: every step the search evaluated (in
batches over several back states, the transitions on the search's coarser curves, each span's
integrals shared over velocity levels, the double supports kept from their converged
iteration) has the reason and, to 1e-10 relative, the cost of one default ``cost_landscape``
call per back state."""

from __future__ import annotations

import numpy as np
import pytest

import planner
from planner.model.reasons import Reason
from planner.planners import common, dp
from planner.planners.common import plan_path, search_terrain, step_model
from planner.step.landscape import OK, SEARCH_TRANSITION_NODES, cost_landscape

BUMP = {
    "terrain": {"points": [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.08], [0.6, 0.08], [1.5, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.3, "heading": 5, "z": 1.05},
                               {"x": 1.2, "heading": 0, "z": 1.0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.4},
    "solver": {"foot_search": "grid", "grid_step": 0.02},
}
ROUGH = {
    "terrain": {"generator": "rough", "x_range": [-1.0, 2.0], "spacing": 0.1,
                "amplitude": 0.03, "seed": 7},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.97, "heading": 0},
                 "waypoints": [{"x": 0.6, "z": 1.02, "heading": 0},
                               {"x": 1.8, "z": 0.95, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.2},
    "solver": {"foot_search": "grid", "grid_step": 0.01},
}
CASES = {
    "bump": (BUMP, {}),
    "bump range": (BUMP, {"apex_velocity": [0.8, 1.2], "max_velocity_change": 0.1}),
    "rough": (ROUGH, {}),
    "rough range": (ROUGH, {"apex_velocity": [0.8, 1.2], "goal_x": -0.1}),
}


def problem_of(spec: dict, gait: dict, double_support: float, levels: int = 4,
               min_swing_time: float | None = None):
    spec = {k: dict(v) for k, v in spec.items()}
    spec["gait"] = {**spec["gait"], **gait, "double_support": double_support,
                    "min_swing_time": min_swing_time}
    spec["solver"] = {**spec["solver"], "velocity_levels": levels}
    return planner.load_problem(spec)


def explored(problem):
    path = plan_path(problem, 0.0)
    ctx = common.Context(problem, "dp", path.path, path, step_model(problem), None, None, 0.0)
    return ctx, dp.explore(ctx, dp.Velocities.of(problem))


@pytest.mark.parametrize("double_support, min_swing", [(0.0, None), (0.1, None)])
@pytest.mark.parametrize("case", list(CASES))
def test_search_steps_equal_one_plain_landscape_per_back_state(case, double_support, min_swing):
    spec, gait = CASES[case]
    problem = problem_of(spec, gait, double_support, min_swing_time=min_swing)
    ctx, graph = explored(problem)
    S = len(graph.velocities)
    values = graph.velocities.values
    src, dst, cost, reason = graph.arrays()
    if double_support and min_swing is None:
        # the automatic 0.2 s swing limit refuses most steps at 1 m/s: the search explores
        # less, and its swing verdicts are compared too
        assert len(src) > 50 and np.sum(reason == OK) > 10
        assert np.sum(reason == int(Reason.MIN_SWING)) > 50
    else:
        assert len(src) > 200 and np.sum(reason == OK) > 100
    xs, zs, sl = (np.asarray(a, float) for a in (graph.x, graph.z, graph.slope))
    terrain = search_terrain(problem, ctx.path)
    got_cost, got_reason = np.full(len(src), np.nan), np.zeros(len(src), int)
    for state in np.unique(src):
        rows = np.flatnonzero(src == state)
        back, front = state // S, dst[rows] // S
        land = cost_landscape(ctx.path, [xs[back], zs[back]],
                              np.column_stack([xs[front], zs[front]]), values[state % S],
                              values[dst[rows] % S], ctx.model, back_slope=sl[back],
                              front_slopes=terrain.slope(xs[front]))
        got_cost[rows], got_reason[rows] = land.cost, land.reason
    np.testing.assert_array_equal(reason, got_reason)
    ok = reason == OK
    np.testing.assert_allclose(cost[ok], got_cost[ok], rtol=1e-10, atol=0)
    assert np.all(np.isnan(cost[~ok]))


@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_search_transitions_are_the_models_to_rounding(double_support):
    """The coarser curves that locate the search's transitions give the model's transitions,
    verdicts and costs (independently: the landscape with the model's nodes everywhere)."""
    problem = problem_of(ROUGH, {"apex_velocity": [0.8, 1.2]}, double_support)
    path = plan_path(problem, 0.0).path
    model = step_model(problem)
    assert SEARCH_TRANSITION_NODES < model.nodes
    rng = np.random.default_rng(5)
    terrain = search_terrain(problem, path)
    m = 1200     # the 0.2 s swing limit at 0.1 s of double support refuses most of them
    xb = rng.uniform(-0.6, 1.0, m)
    xf = xb + rng.uniform(0.15, 0.35, m)
    backs = np.column_stack([xb, terrain.height(xb)])
    feet = np.column_stack([xf, terrain.height(xf)])
    v1 = rng.uniform(0.8, 1.2, m)
    v2 = np.clip(v1 + rng.uniform(-0.15, 0.15, m), 0.8, 1.2)
    args = (path, backs, feet, v1, v2, model)
    kw = dict(back_slope=terrain.slope(xb), front_slopes=terrain.slope(xf))
    plain = cost_landscape(*args, **kw)
    fast = cost_landscape(*args, curves=False, transition_nodes=SEARCH_TRANSITION_NODES, **kw)
    np.testing.assert_array_equal(plain.reason, fast.reason)
    ok = plain.feasible
    assert ok.sum() > 30
    np.testing.assert_allclose(fast.transitions.x[ok], plain.transitions.x[ok], rtol=0,
                               atol=1e-13)
    np.testing.assert_allclose(fast.cost[ok], plain.cost[ok], rtol=1e-10, atol=0)
    if double_support:
        np.testing.assert_allclose(fast.support.x_td[ok], plain.support.x_td[ok], rtol=0,
                                   atol=1e-12)
