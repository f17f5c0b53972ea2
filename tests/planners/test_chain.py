"""The ``nlp`` planner's default local solver, Newton on dp's chain of footholds
(planner.planners.chain), and greedy's foothold refinement, with the instant switch (T = 0)
and a double support (T = 0.1): locally optimal to +-1 mm, never worse than dp, infeasible
where dp is, equal to the whole-sequence Ipopt NLP where both run."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pytest

import planner
from planner.planners.common import evaluate_step, plan_path, search_terrain, step_model, usable
from planner.problems import PROBLEMS_DIR

from .test_dp import BUMP

T_VALUES = (0.0, 0.1)
#: The bump reaching farther (more steps, footholds on both slopes and the plateau).
LONG_BUMP = {**BUMP, "gait": {**BUMP["gait"], "goal_x": 0.9}}


def problem(name: str, T: float, **solver):
    if name in ("BUMP", "LONG_BUMP"):
        spec = BUMP if name == "BUMP" else LONG_BUMP
        p = planner.load_problem({**spec, "gait": {**spec["gait"], "double_support": T}})
    else:
        p = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
        p = replace(p, gait=replace(p.gait, double_support=T))
    return replace(p, solver=replace(p.solver, **solver)) if solver else p


@cache
def path_of(name: str):
    return plan_path(problem(name, 0.0), 0.0)


@cache
def plans(name: str, T: float):
    """(problem, dp plan, nlp plan) on one CoM path."""
    p = problem(name, T)
    path = path_of(name)
    return (p, planner.solve(p, planner="dp", path_plan=path),
            planner.solve(p, planner="nlp", path_plan=path))


def total(plan) -> float:
    return sum(s.cost for s in plan.steps)


def certified(plan) -> None:
    report = planner.verify_plan(plan)
    failed = {k: c for k, c in report["checks"].items() if c["enforced"] and not c["ok"]}
    assert report["ok"], failed


def moves(p, plan, greedy: bool = False):
    """Every foothold after F0 moved by +-1 mm along the terrain, the others and the velocities
    kept: ``(k, d, change)`` of each feasible move, the change of the total (greedy: of the
    moved foot's own step, its back foot kept, as the greedy rule scores it)."""
    terrain = search_terrain(p, plan.path)
    model = replace(step_model(p), phase="exact", transition="root")
    feet = plan.footholds
    v = [plan.steps[0].v_back] + [s.v_front for s in plan.steps]
    n, goal = len(plan.steps), p.gait.goal_x
    out = []
    for k in range(1, n + 1):
        for d in (-1e-3, 1e-3):
            x = feet[k, 0] + d
            if not terrain.allowed(x) or (k == n) != (x >= goal - 1e-12):
                continue
            moved = np.array([x, float(terrain.height(x))])
            old = new = 0.0
            lands = []
            for j in ((k,) if greedy else (k, k + 1)):
                if j > n:
                    continue
                back = moved if j == k + 1 else feet[j - 1]
                front = moved if j == k else feet[j]
                lands.append(evaluate_step(plan.path, terrain, back, front, v[j - 1], v[j],
                                           model))
                old += plan.steps[j - 1].cost
                new += float(lands[-1].cost[0])
            if lands and all(usable(land) for land in lands):
                out.append((k, d, new - old))
    return out


@pytest.mark.parametrize("T", T_VALUES)
@pytest.mark.parametrize("name", ["BUMP", "LONG_BUMP", "step_up"])
def test_no_one_millimetre_move_lowers_the_total(name, T):
    p, _dp, plan = plans(name, T)
    assert plan.message.startswith("Newton on dp's footholds"), plan.message
    tol = 1e-9 * max(1.0, total(plan))
    tried = moves(p, plan)
    assert len(tried) >= len(plan.steps) // 2
    assert all(change >= -tol for _, _, change in tried), \
        [m for m in tried if m[2] < -tol]


@pytest.mark.parametrize("name", ["slope", "step_up", "step_down", "stairs"])
def test_at_the_defaults_no_one_millimetre_move_lowers_the_total(name):
    """The issue's bar on shipped problems as a user plans them (0.1 s of double support, the
    automatic 0.2 s swing floor): no foothold moved by +-1 mm, with no margin rule, lowers the
    total S of a feasible plan."""
    p, _dp, plan = plans(name, 0.1)
    assert p.gait.swing_time_floor == pytest.approx(0.2)
    tol = 1e-9 * max(1.0, total(plan))
    tried = moves(p, plan)
    assert tried
    assert all(change >= -tol for _, _, change in tried), [m for m in tried if m[2] < -tol]


@pytest.mark.parametrize("T", T_VALUES)
@pytest.mark.parametrize("name", ["BUMP", "LONG_BUMP", "step_up", "slope",
                                  pytest.param("stairs", marks=pytest.mark.slow),
                                  pytest.param("rough", marks=pytest.mark.slow)])
def test_never_worse_than_dp_and_certified(name, T):
    _, dp, plan = plans(name, T)
    assert plan.ok and plan.planner == "nlp" and len(plan.steps) == len(dp.steps)
    assert total(plan) <= total(dp)
    if T > 0:
        for s in plan.steps:
            assert s.double_support.duration == pytest.approx(T, abs=1e-9)
    certified(plan)


def test_it_moves_footholds_off_the_grid():
    """On the bump the grid's optimum is not the continuous one: the total drops."""
    for T in T_VALUES:
        _, dp, plan = plans("LONG_BUMP", T)
        assert total(plan) < total(dp) - 1e-6
        assert not np.allclose(plan.footholds, dp.footholds, atol=1e-6)


@pytest.mark.parametrize("name", ["BUMP", "LONG_BUMP", "step_up"])
def test_equals_the_whole_sequence_ipopt_nlp_at_T_0(name):
    """Where Ipopt converges below dp's total the two agree; on LONG_BUMP it converges to a
    worse point (the plan keeps dp's), and Newton is the lower."""
    p, dp, plan = plans(name, 0.0)
    ipopt = planner.solve(replace(p, solver=replace(p.solver, foot_solver="ipopt")),
                          planner="nlp", path_plan=path_of(name))
    assert ipopt.message.startswith("whole-sequence NLP")
    if total(ipopt) < total(dp):
        assert total(plan) == pytest.approx(total(ipopt), rel=1e-8)
        assert np.allclose(plan.footholds, ipopt.footholds, atol=1e-4)
    else:
        assert name == "LONG_BUMP" and "not below the warm start" in ipopt.message
        assert total(plan) < total(ipopt) - 1e-3


def test_infeasible_stays_infeasible():
    """A double support no first step accommodates: dp fails, and so does nlp (exit 3's
    error, naming the field)."""
    for name in ("dp", "nlp"):
        with pytest.raises(planner.InfeasibleError, match="gait.double_support"):
            planner.solve(problem("BUMP", 2.0), planner=name, path_plan=path_of("BUMP"))


def test_ipopt_with_a_double_support_runs_newton_and_says_so():
    p = problem("BUMP", 0.1, foot_solver="ipopt")
    plan = planner.solve(p, planner="nlp", path_plan=path_of("BUMP"))
    _, _, newton = plans("BUMP", 0.1)
    assert plan.message.startswith("Newton on dp's footholds")
    assert "knows the instant switch only" in plan.message
    assert np.array_equal(plan.footholds, newton.footholds)


class Phases:
    """A progress listener recording the NLP phase's events."""

    def __init__(self):
        self.events = []

    def __call__(self, i, step):
        pass

    def phase(self, name, event, value=None):
        self.events.append((name, event, value))


@pytest.mark.parametrize("T", T_VALUES)
def test_progress_advances_while_it_solves(T):
    listener = Phases()
    planner.solve(problem("LONG_BUMP", T), planner="nlp", path_plan=path_of("LONG_BUMP"),
                  progress=listener)
    mine = [(e, v) for n, e, v in listener.events if n == "whole-sequence NLP"]
    assert mine[0] == ("start", None) and mine[-1] == ("end", None)
    values = [v for e, v in mine if e == "advance"]
    assert len(values) >= 3      # one per Newton iteration, solve and descent round, then the end
    assert 0 < values[0] < 1 and values[-1] == 1.0
    assert all(a <= b for a, b in zip(values, values[1:]))


@pytest.mark.parametrize("T", T_VALUES)
def test_greedy_refinement_is_locally_optimal(T):
    """greedy with foot_search nlp (Newton per step): no +-1 mm move of a refined foothold
    lowers its own step's cost (its back foot kept), with and without a double support."""
    p = problem("LONG_BUMP", T, foot_search="nlp", foot_solver="newton")
    plan = planner.solve(p, planner="greedy", path_plan=path_of("LONG_BUMP"))
    assert not plan.warnings
    refined = {s.index for s in plan.steps if s.nlp is not None and s.nlp.used}
    assert refined
    tol = 1e-9 * max(1.0, total(plan))
    tried = [m for m in moves(p, plan, greedy=True) if m[0] in refined]
    assert tried
    assert all(change >= -tol for _, _, change in tried), [m for m in tried if m[2] < -tol]
    certified(plan)


def test_greedy_with_ipopt_and_a_double_support_refines_by_newton_and_warns():
    p = problem("BUMP", 0.1, foot_search="nlp", foot_solver="ipopt")
    with pytest.warns(RuntimeWarning, match="refined by Newton"):
        plan = planner.solve(p, planner="greedy", path_plan=path_of("BUMP"))
    assert all(s.nlp is not None and s.nlp.solver == "newton" for s in plan.steps)
    certified(plan)
