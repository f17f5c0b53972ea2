"""The numpy foothold refinement (planner/step/newton.py) against Ipopt, the reference: the same
optimum on every shipped problem's greedy steps, never worse than the grid, always feasible;
and the greedy path with it loads no CasADi model."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.results.plan import Plan
from planner.planners.common import build_foothold_nlp, search_terrain, step_model
from planner.step.grid import grid_search
from planner.step.landscape import cost_landscape
from planner.step.newton import newton_search, start_point
from planner.step.refine import nlp_search
from planner.step.select import score, score_scale, tie_tolerance

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ["flat", "gap", "slope", "stairs", "step_down", "step_up", "rough", "paper_fig5a",
           "paper_fig5d"]
#: The two refinements reach the same score to this fraction of the step's score scale (the
#: largest |score| of its landscape): the tie tolerance's relative part, below which the
#: selection cannot tell two footholds apart. Measured: 4e-11.
AGREE = 1e-9


def _steps(name: str):
    """Each greedy step of shipped problem ``name`` (as planned by default): its grid search and
    both refinements from the same grid."""
    problem = planner.load_problem(ROOT / "planner" / "problems" / f"{name}.yaml")
    plan = planner.solve(problem, planner="greedy")
    model = step_model(problem)
    terrain = search_terrain(problem, plan.path)
    nlp = build_foothold_nlp(problem, plan.path, model)
    weight = problem.gait.progress_weight
    for s in plan.steps:
        grid = grid_search(plan.path, terrain, s.back, s.v_back, s.v_front, model,
                           problem.solver.grid_step, weight, problem.solver.tie_break)
        fast = newton_search(plan.path, terrain, s.back, s.v_back, s.v_front, model, grid, weight)
        ref = nlp_search(nlp, plan.path, terrain, s.back, s.v_back, s.v_front, model, grid, weight)
        yield plan, model, terrain, s, grid, fast, ref, weight


@pytest.mark.parametrize("name", SHIPPED)
def test_newton_reaches_ipopts_optimum_never_worse_than_the_grid_and_feasible(name):
    for plan, model, terrain, s, grid, fast, ref, weight in _steps(name):
        where = f"{name} step {s.index}"
        land = grid.landscape
        scores = score(land.cost, land.feet[:, 0] - s.back[0], weight)
        scale = max(score_scale(scores), 1e-12)
        mine = score(fast.cost, fast.foot[0] - s.back[0], weight)
        theirs = score(ref.cost, ref.foot[0] - s.back[0], weight)
        grid_score = score(grid.cost, grid.foot[0] - s.back[0], weight)
        assert fast.solver == "newton" and ref.solver == "ipopt"
        # the same optimum (or a better one) within AGREE of the step's scale
        assert mine <= theirs + AGREE * scale, (where, fast, ref)
        # never worse than the grid point it starts from; used only with a real gain
        assert mine <= grid_score, where
        if fast.improved:
            assert mine < grid_score - tie_tolerance(scores), where
        else:
            assert np.array_equal(fast.foot, grid.foot) and fast.cost == grid.cost, where
        # feasible, and its cost the landscape's of that foot alone
        again = cost_landscape(plan.path, s.back, fast.foot[None], s.v_back, s.v_front, model,
                               back_slope=float(terrain.slope(s.back[0])),
                               front_slopes=[float(terrain.slope(fast.foot[0]))],
                               allowed=np.atleast_1d(terrain.allowed(fast.foot[0])))
        assert again.feasible[0], where
        assert again.cost[0] == pytest.approx(fast.cost, rel=1e-9, abs=1e-12), where
        assert abs(fast.foot[1] - float(terrain.height(fast.foot[0]))) <= 1e-12, where
        # the evaluation handed to the record is the chosen foot's
        handed = fast.chosen_landscape(terrain, grid)
        if handed is not None:
            assert np.array_equal(handed.feet[0], fast.foot)
            assert handed.cost[0] == fast.cost


def test_newton_finds_a_dip_between_grid_points():
    """step_up on a 1 cm grid: at x = -0.1 m (the window's lower bound) the score rises to the
    grid's next point, but dips to 0.96 between them, where Ipopt's barrier start finds it;
    the first batch's scan finds it too."""
    import yaml

    from planner.overrides import apply_overrides
    raw = yaml.safe_load((ROOT / "planner" / "problems" / "step_up.yaml").read_text())
    raw = apply_overrides(raw, ["gait.goal_x=0.4", "solver.grid_step=0.01",
                                "solver.foot_solver=ipopt", "gait.double_support=0"])
    problem = planner.load_problem(raw)
    plan = planner.solve(problem, planner="greedy")
    model, terrain = step_model(problem), search_terrain(problem, plan.path)
    s = next(s for s in plan.steps if s.nlp.used)
    grid = grid_search(plan.path, terrain, s.back, s.v_back, s.v_front, model, 0.01)
    fast = newton_search(plan.path, terrain, s.back, s.v_back, s.v_front, model, grid)
    assert fast.improved and fast.cost < 0.9 * grid.cost
    assert fast.cost == pytest.approx(s.nlp.cost, rel=1e-9)
    assert fast.foot[0] == pytest.approx(s.nlp.to[0], abs=1e-6)


def test_the_default_greedy_refinement_is_newton_and_named_in_the_record():
    """(The refinement knows the instant switch only: gait.double_support 0.)"""
    problem = planner.load_problem(ROOT / "planner" / "problems" / "step_up.yaml")
    problem = replace(problem, gait=replace(problem.gait, double_support=0.0))
    plan = planner.solve(problem, planner="greedy")
    assert plan.problem.solver.foot_solver == "newton"
    assert all(s.nlp.solver == "newton" for s in plan.steps)
    again = Plan.from_dict(plan.to_dict())
    assert all(s.nlp.solver == "newton" for s in again.steps)
    assert planner.verify_plan(plan)["ok"]


def test_greedy_with_newton_builds_no_casadi_model():
    """The Newton refinement loads neither foothold NLP nor the symbolic phase curves."""
    code = (
        "import sys, warnings\n"
        "warnings.simplefilter('ignore')\n"
        "import planner\n"
        "from planner.overrides import apply_overrides\n"
        "import yaml\n"
        f"raw = yaml.safe_load(open({str(ROOT / 'planner/problems/step_up.yaml')!r}).read())\n"
        "raw = apply_overrides(raw, ['solver.planner=greedy', 'solver.path_search=family',\n"
        "                            'gait.double_support=0'])\n"
        "plan = planner.solve(planner.load_problem(raw))\n"
        "assert plan.ok and plan.steps[0].nlp.solver == 'newton'\n"
        "bad = [m for m in ('planner.step.foot_nlp', 'planner.step.sequence_nlp',\n"
        "                   'planner.phase.symbolic') if m in sys.modules]\n"
        "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


@pytest.mark.parametrize("points", [3, 4, 5, 7])
def test_start_point_is_the_fit_minimum_on_the_bracket(points):
    """start_point is the minimum over [lo, hi] of numpy.polyfit's polynomial through the
    (up to five) feasible scores nearest the start: checked against that polynomial on a dense
    sample of the bracket (an independent minimisation)."""
    rng = np.random.default_rng(10 + points)
    h = 0.005
    for _ in range(200):
        xs = 1.0 + h * np.arange(points)
        sc = 3.0 + rng.normal(size=points) * 1e-3
        j = int(rng.integers(0, points))
        lo = xs[j - 1] if j > 0 else xs[j]
        hi = xs[j + 1] if j < points - 1 else xs[j]
        a = min(max(j - 2, 0), max(points - 5, 0))     # the five (or all) nearest j
        b = min(a + 5, points)
        u = start_point(xs, sc, j, lo, hi)
        assert lo - 1e-15 <= u <= hi + 1e-15
        fit = np.polyfit(xs[a:b] - xs[j], sc[a:b], b - a - 1)
        dense = np.linspace(lo, hi, 20001)
        best = np.polyval(fit, dense - xs[j]).min()
        assert np.polyval(fit, u - xs[j]) <= best + 1e-12