"""The ``dp`` planner: the exact optimum of the plan's total cost over the candidate grid."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

import planner
from planner.errors import InfeasibleError, SpecError
from planner.planners import PLANNERS, DpPlanner
from planner.planners import common
from planner.planners.common import plan_path, search_terrain, step_model, velocity_levels
from planner.planners import dp
from planner.planners.dp import DEDUP_TOL, Known
from planner.problems import PROBLEMS_DIR
from planner.step.landscape import cost_landscape

#: A curved CoM path over a bump, a few coarse steps: small enough to enumerate.
BUMP = {
    "terrain": {"points": [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.08], [0.6, 0.08], [1.5, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.3, "heading": 5, "z": 1.05},
                               {"x": 1.2, "heading": 0, "z": 1.0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.3},
    "solver": {"foot_search": "grid", "grid_step": 0.05},
}


def problem_of(spec: dict, **sections):
    """A problem from ``spec`` with some sections' fields replaced (``gait={...}``)."""
    spec = {k: dict(v) for k, v in spec.items()}
    for name, fields in sections.items():
        spec[name] = {**spec[name], **fields}
    return planner.load_problem(spec)


@lru_cache(maxsize=None)
def bump_path():
    return plan_path(problem_of(BUMP), 0.0)


def total(plan, weight: float = 0.0) -> float:
    return sum(s.cost for s in plan.steps) + weight * len(plan.steps)


def certified(plan) -> None:
    report = planner.verify_plan(plan)
    failed = {k: c for k, c in report["checks"].items() if c["enforced"] and not c["ok"]}
    assert report["ok"], failed


def enumerate_best(problem, path, levels=None):
    """Independently of the planner: every foothold sequence from F0 to the goal (recursion
    over the grid windows of ``terrain.candidates``, each pair's cost from ``cost_landscape``),
    and the least ``sum S + step_weight * N``. With ``levels`` (velocities), every velocity
    sequence too, within ``max_velocity_change`` and the start/end pins."""
    gait, lo_hi = problem.gait, problem.robot.step_length
    terrain = search_terrain(problem, path)
    model = step_model(problem)
    spacing = problem.solver.grid_step
    vs = [gait.apex_velocity] if levels is None else list(levels)
    dv = math.inf if levels is None or gait.max_velocity_change is None \
        else gait.max_velocity_change

    @lru_cache(maxsize=None)
    def pairs(x: float, v: float, w: float):
        xs = terrain.candidates(spacing, x + lo_hi[0], x + lo_hi[1])
        if not len(xs):
            return ()
        feet = np.column_stack([xs, terrain.height(xs)])
        land = cost_landscape(path, [x, float(terrain.height(x))], feet, v, w, model,
                              back_slope=float(terrain.slope(x)), front_slopes=terrain.slope(xs))
        return tuple((float(f), float(c)) for f, c, ok in zip(xs, land.cost, land.feasible) if ok)

    def done(x):
        return x >= gait.goal_x - 1e-12

    @lru_cache(maxsize=None)
    def best_from(x: float, v: float) -> float:
        best = math.inf
        for w in vs:
            if abs(w - v) > dv + 1e-12:
                continue
            for f, c in pairs(x, v, w):
                if done(f):
                    if gait.end_velocity is None or abs(w - gait.end_velocity) < 1e-12:
                        best = min(best, c + gait.step_weight)
                else:
                    best = min(best, c + gait.step_weight + best_from(f, w))
        return best

    starts = vs if gait.start_velocity is None or levels is None else [gait.start_velocity]
    return min(best_from(float(gait.first_foot), v) for v in starts)


def match_one_by_one(known_x, known_id, windows, first_new):
    """The footholds of each window in turn, as the search numbered them one window at a
    time: the known one within DEDUP_TOL (its neighbour below first, then above), else new."""
    known_x, known_id, fresh, out = list(known_x), list(known_id), first_new, []
    for xs in windows:
        got = []
        for x in xs:
            i = int(np.searchsorted(known_x, x))
            if i > 0 and abs(known_x[i - 1] - x) <= DEDUP_TOL:
                got.append(known_id[i - 1])
            elif i < len(known_x) and abs(known_x[i] - x) <= DEDUP_TOL:
                got.append(known_id[i])
            else:
                got.append(None)
        for k, x in enumerate(xs):           # a window's new footholds join after it
            if got[k] is None:
                got[k] = fresh
                i = int(np.searchsorted(known_x, x))
                known_x.insert(i, x)
                known_id.insert(i, fresh)
                fresh += 1
        out.extend(got)
    return out, known_x, known_id


@pytest.mark.parametrize("jitter", [0.0, 0.3e-12, 0.8e-12, 1.5e-12])
def test_known_footholds_matched_as_one_window_at_a_time(jitter):
    """One lookup for a stretch's windows numbers their footholds as matching them one after
    the other does, also where candidates within rounding of each other chain past
    DEDUP_TOL (then the windows are matched in turn)."""
    rng = np.random.default_rng(7)
    grid = np.round(np.arange(0.0, 1.0, 0.01), 12)
    known_x = grid[:40] + rng.uniform(-0.4e-12, 0.4e-12, 40)
    windows = []
    for j in range(12):
        lo = 10 + 3 * j
        xs = grid[lo:lo + 35] + rng.choice([0.0, jitter, -jitter], 35)
        windows.append(np.sort(xs))
    xs = np.concatenate(windows)
    starts = np.cumsum([0] + [len(w) for w in windows])
    added = []

    def add(new_x):
        added.extend(new_x.tolist())
        return np.arange(40 + len(added) - len(new_x), 40 + len(added))

    known = Known(known_x.copy(), np.arange(40))
    ids = known.match(xs, starts, add)
    want, want_x, want_id = match_one_by_one(known_x, np.arange(40), windows, 40)
    assert ids.tolist() == want
    assert known.x.tolist() == want_x and known.id.tolist() == want_id
    assert added == [want_x[want_id.index(k)] for k in range(40, 40 + len(added))]


def test_batches_group_steps_by_the_path_pieces_they_span():
    rng = np.random.default_rng(3)
    back = rng.integers(0, 4, 3000)
    front = back + rng.choice([0, 0, 0, 1, 2], 3000)
    front[:20] = back[:20] = 7                  # small groups
    front[20:30], back[20:30] = 7, 6
    out = common.batches(back, front, 8)
    rows = np.concatenate(out)
    assert np.array_equal(np.sort(rows), np.arange(3000))
    joined = 0
    for b in out:
        span = front[b].max() - back[b].min() + 1
        assert len(b) <= min(common.BATCH_ROWS, max(1, common.BATCH_PANELS // span))
        assert np.all(np.diff(b) > 0)           # the steps' order kept in a batch
        joined += len(set(zip(back[b], front[b]))) > 1
    assert joined and len(out) < len(set(zip(back, front)))
    assert any(set(back[b]) == {6, 7} for b in out)
    cost = sum(common.batch_cost(len(b), front[b].max() - back[b].min() + 1) for b in out)
    alone = sum(common.batch_cost(np.sum((back == lo) & (front == hi)), hi - lo + 1)
                for lo, hi in set(zip(back, front)))
    assert cost <= alone                         # joined only where that costs less


def to_go_one_by_one(graph, src, dst, cost, first):
    """Bellman's recursion one state at a time, in decreasing x (the reference)."""
    S = len(graph.velocities)
    xs = np.asarray(graph.x)
    n = len(xs) * S
    h, steps, nxt = np.full(n, np.inf), np.zeros(n, int), np.full(n, -1)
    sink = np.repeat(xs >= graph.goal_x - 1e-12, S)
    h[sink] = 0.0
    for foot in np.argsort(-xs, kind="stable"):
        for s in range(foot * S, foot * S + S):
            a, b = first[s], first[s + 1]
            if a == b or sink[s]:
                continue
            t = dst[a:b]
            total = cost[a:b] + h[t]
            fin = np.isfinite(total)
            if fin.any():
                k = dp.pick(total, steps[t], xs[t // S], fin)
                h[s], steps[s], nxt[s] = total[k], steps[t[k]] + 1, t[k]
    return h, steps, nxt


@pytest.mark.parametrize("gait, weight", [({}, 0.0), ({}, 0.5), (
    {"apex_velocity": [0.8, 1.2], "max_velocity_change": 0.1, "goal_x": 0.6}, 0.0)])
def test_recursion_by_layers_equals_one_state_at_a_time(gait, weight):
    problem = problem_of(BUMP, gait={"goal_x": 1.0, **gait},
                         solver={"grid_step": 0.02, "velocity_levels": 3})
    path = bump_path()
    ctx = common.Context(problem, "dp", path.path, path, step_model(problem), None, None, 0.0)
    graph = dp.explore(ctx, dp.Velocities.of(problem))
    src, dst, cost, first = dp.feasible_edges(graph, weight, by_source=True)
    got = dp.to_go(graph, src, dst, cost)
    want = to_go_one_by_one(graph, src, dst, cost, first)
    for a, b in zip(got, want):
        assert a.tobytes() == b.tobytes()
    assert np.isfinite(got[0]).sum() > 10


def test_registered():
    assert PLANNERS["dp"] is DpPlanner
    assert DpPlanner.uses_foothold_nlp is False


def test_batched_landscape_equals_one_call_per_back_foot():
    problem = problem_of(BUMP, solver={"grid_step": 0.02})
    path = bump_path().path
    terrain, model = search_terrain(problem, path), step_model(problem)
    backs, feet, slopes, singles = [], [], [], []
    for x in (-0.6, -0.5, -0.3, 0.0):
        xs = terrain.candidates(0.02, x + 0.15, x + 0.35)
        f = np.column_stack([xs, terrain.height(xs)])
        back = [x, float(terrain.height(x))]
        singles.append(cost_landscape(path, back, f, 1.0, 0.9, model,
                                      back_slope=float(terrain.slope(x)),
                                      front_slopes=terrain.slope(xs)))
        backs.append(np.tile(back, (len(xs), 1)))
        feet.append(f)
        slopes.append(terrain.slope(xs))
    backs = np.vstack(backs)
    batch = cost_landscape(path, backs, np.vstack(feet), 1.0, np.full(len(backs), 0.9), model,
                           back_slope=terrain.slope(backs[:, 0]),
                           front_slopes=np.concatenate(slopes))
    one = np.concatenate([s.cost for s in singles])
    assert np.array_equal(batch.reason, np.concatenate([s.reason for s in singles]))
    np.testing.assert_allclose(batch.cost, one, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(batch.transitions.x, np.concatenate([s.transitions.x
                                                                    for s in singles]),
                               rtol=0, atol=1e-13)


@pytest.mark.parametrize("weight", [0.0, 0.5])
def test_equals_exhaustive_enumeration(weight):
    problem = problem_of(BUMP, gait={"step_weight": weight})
    plan = planner.solve(problem, path_plan=bump_path(), planner="dp")
    assert plan.status == "ok" and plan.planner == "dp"
    assert len(plan.steps) <= 6
    best = enumerate_best(problem, bump_path().path)
    assert total(plan, weight) == pytest.approx(best, rel=1e-7, abs=1e-12)
    certified(plan)


def test_velocity_range_equals_exhaustive_enumeration():
    problem = problem_of(BUMP, gait={"apex_velocity": [0.8, 1.2], "max_velocity_change": 0.1,
                                     "goal_x": 0.1},
                         solver={"velocity_levels": 3, "grid_step": 0.05})
    plan = planner.solve(problem, path_plan=bump_path(), planner="dp")
    levels = velocity_levels(problem.gait, 3)
    assert total(plan) == pytest.approx(enumerate_best(problem, bump_path().path, levels),
                                        rel=1e-7, abs=1e-12)


def test_never_worse_than_greedy_on_the_bump():
    problem = problem_of(BUMP, gait={"goal_x": 1.0}, solver={"grid_step": 0.02})
    greedy = planner.solve(problem, path_plan=bump_path(), planner="greedy")
    dp = planner.solve(problem, path_plan=bump_path(), planner="dp")
    assert total(dp) <= total(greedy) * (1 + 1e-7) + 1e-12
    certified(dp)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["step_up", "paper_fig5a", "paper_fig5d", "rough"])
def test_never_worse_than_greedy_grid_on_shipped_problems(name):
    """On the shipped 5 mm grid: the greedy grid plan is one of the dp's paths (the dp's states
    hold every window of the greedy search), so its total is an upper bound."""
    problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
    problem = replace(problem, solver=replace(problem.solver, foot_search="grid"))
    path = plan_path(problem, 0.0)
    greedy = planner.solve(problem, path_plan=path, planner="greedy")
    dp = planner.solve(problem, path_plan=path, planner="dp")
    assert dp.status == "ok"
    assert total(dp) <= total(greedy) * (1 + 1e-7) + 1e-12, (total(dp), total(greedy))
    report = planner.verify_plan(dp)
    failed = {k for k, c in report["checks"].items() if c["enforced"] and not c["ok"]}
    assert not failed, failed


def test_step_weight_trades_steps():
    # min_swing_time 0: the free plan's short steps (the 0.2 s automatic swing limit refuses
    # them at 1 m/s) are what the step weight trades away
    gait = {"goal_x": 1.0, "min_swing_time": 0}
    free = planner.solve(problem_of(BUMP, gait=gait), path_plan=bump_path(), planner="dp")
    heavy = planner.solve(problem_of(BUMP, gait={**gait, "step_weight": 100.0}),
                          path_plan=bump_path(), planner="dp")
    # 1.6 m in steps of at most 0.35 m: five steps at least
    assert len(heavy.steps) == 5 < len(free.steps)
    assert total(free) <= total(heavy)


def test_level_path_takes_the_fewest_longest_steps(small_yaml):
    import yaml
    spec = yaml.safe_load(small_yaml)
    spec["gait"]["goal_x"] = 0.5          # 1.1 m from F0 at -0.6: three steps of at most 0.4 m
    plan = planner.solve(planner.load_problem(spec), planner="dp")
    lengths = [s.length for s in plan.steps]
    # S = 0 for every step: the fewest steps, each the longest (the last one past the goal,
    # up to the path's end at 0.6 m)
    assert lengths == pytest.approx([0.4, 0.4, 0.4], abs=1e-9)
    assert total(plan) == pytest.approx(0.0, abs=1e-9)
    certified(plan)


@pytest.mark.parametrize("duration", [0.1, 0.0])
def test_velocity_range_obeys_levels_change_window_and_pins(duration):
    # min_swing_time 0: with the automatic 0.2 s swing limit only 0.8-0.9 m/s reach 0.55 m, out
    # of reach of the end pin (the next test); this one is about the levels, change and pins
    problem = problem_of(BUMP, gait={"apex_velocity": [0.8, 1.2], "max_velocity_change": 0.1,
                                     "start_velocity": 0.85, "end_velocity": 1.15,
                                     "goal_x": 0.6, "double_support": duration,
                                     "min_swing_time": 0},
                         solver={"velocity_levels": 5})
    plan = planner.solve(problem, path_plan=bump_path(), planner="dp")
    assert plan.status == "ok"
    levels = velocity_levels(problem.gait, 5)
    vs = [plan.steps[0].v_back] + [s.v_front for s in plan.steps]
    assert vs[0] == pytest.approx(0.85) and vs[-1] == pytest.approx(1.15)
    for v in vs[1:-1]:
        assert np.min(np.abs(levels - v)) < 1e-12
    assert np.all(np.abs(np.diff(vs)) <= 0.1 + 1e-12)
    a, b = problem.gait.transition_bounds
    for s in plan.steps:
        # the handover: the transition, or the double support's middle (each leg half the load)
        ds = s.double_support
        assert (ds is None) == (duration == 0)
        x = s.transition.x if ds is None else 0.5 * (ds.x_td + ds.x_lo)
        f = (x - s.back[0]) / s.length
        assert a - 1e-9 <= f <= b + 1e-9
    for s, t in zip(plan.steps[:-1], plan.steps[1:]):
        assert s.v_front == t.v_back
    certified(plan)


def test_an_end_velocity_out_of_reach_is_named_not_a_keep_out():
    """The farthest foothold's window holds footholds, but the velocities reached there cannot
    change to gait.end_velocity within gait.max_velocity_change."""
    problem = problem_of(BUMP, gait={"apex_velocity": [0.8, 1.2], "max_velocity_change": 0.1,
                                     "start_velocity": 0.85, "end_velocity": 1.15,
                                     "goal_x": 0.6, "double_support": 0.1},
                         solver={"velocity_levels": 5})
    with pytest.raises(InfeasibleError) as err:
        planner.solve(problem, path_plan=bump_path(), planner="dp")
    text = str(err.value)
    assert "gait.max_velocity_change (0.1 m/s)" in text and "keep-out" not in text
    reached = [float(v) for v in text.split("reached at ")[1].split(" m/s")[0].split(", ")]
    # none of them within the change of the end pin
    assert reached and all(abs(v - 1.15) > 0.1 + 1e-9 for v in reached)
    assert err.value.partial.steps


def test_unreachable_goal_fails_with_the_farthest_partial_plan():
    # min_swing_time 0: the test is about the keep-out zone; with the automatic 0.2 s swing
    # limit the short steps up to it are refused before it (tests/planners/test_min_swing.py)
    problem = problem_of(BUMP, terrain={"no_step": [[0.0, 0.5]]},
                         gait={"goal_x": 1.0, "min_swing_time": 0})
    with pytest.raises(InfeasibleError) as err:
        planner.solve(problem, path_plan=bump_path(), planner="dp")
    partial = err.value.partial
    assert partial.status == "infeasible" and partial.steps
    last = partial.steps[-1].front[0]
    assert last <= 0.0 + 1e-9 and last >= 0.0 - 0.35
    assert "up to x=" in str(err.value) and "keep-out" in str(err.value)
    assert err.value.reasons


def test_per_foothold_velocities_are_refused():
    problem = problem_of(BUMP, gait={"apex_velocities": [1.0, 0.9]})
    with pytest.raises(SpecError, match="gait.apex_velocities"):
        planner.solve(problem, path_plan=bump_path(), planner="dp")


def test_progress_reports_every_step():
    seen = []
    plan = planner.solve(problem_of(BUMP), path_plan=bump_path(), planner="dp",
                         progress=lambda i, s: seen.append((i, s.front[0])))
    assert seen == [(s.index, s.front[0]) for s in plan.steps]
    assert "steps" in plan.timings
    for s in plan.steps:
        assert s.grid is None and s.nlp is None and len(s.landscape) > 0
        assert np.any(np.abs(s.landscape.x - s.front[0]) < 1e-12)


def test_max_steps_bounds_the_optimum():
    # min_swing_time 0: the free optimum takes more than five short steps (the automatic 0.2 s
    # swing limit refuses them at 1 m/s), so that max_steps 5 binds
    gait = {"goal_x": 1.0, "min_swing_time": 0}
    free = planner.solve(problem_of(BUMP, gait=gait), path_plan=bump_path(), planner="dp")
    assert len(free.steps) > 5
    five = planner.solve(problem_of(BUMP, gait={**gait, "max_steps": 5}),
                         path_plan=bump_path(), planner="dp")
    heavy = planner.solve(problem_of(BUMP, gait={**gait, "step_weight": 100.0}),
                          path_plan=bump_path(), planner="dp")
    assert len(five.steps) <= 5
    # the least S over plans of at most five steps: no worse than the fewest-steps optimum
    assert total(free) <= total(five) <= total(heavy) * (1 + 1e-7) + 1e-12
    certified(five)
