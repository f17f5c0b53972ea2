"""The sequential footstep loop on every shipped problem: properties of the plans."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import planner
from planner.model.dynamics import dw_dx
from planner.step.landscape import cost_landscape
from planner.planners.common import step_model
from planner.geometry.path import ComPath
from planner.results.serialize import path_from_dict
from planner.problems import PROBLEMS_DIR, shipped_problems

FEASIBLE = [name for name in shipped_problems() if not name.startswith("infeasible")]
INFEASIBLE = [name for name in shipped_problems() if name.startswith("infeasible")]
#: The shipped problems that plan in under a second. Each of the others takes about a second or
#: more, so a test on its plan takes over 2 s when run on its own, and is marked slow (the session
#: cache shares a plan only between tests that run together).
QUICK = ("flat", "gap", "paper_fig5a")


_INSTANT: dict = {}


def instant_plan(name: str):
    """Shipped ``name`` by the greedy loop with the paper's instant switch (its foothold NLP and
    its transition's closed form know no double support)."""
    if name not in _INSTANT:
        problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
        problem = replace(problem, gait=replace(problem.gait, double_support=0.0))
        _INSTANT[name] = planner.solve(problem, planner="greedy")
    return _INSTANT[name]


def shipped(names, quick=QUICK):
    """``names`` as test parameters, those not in ``quick`` marked slow."""
    return [pytest.param(n, marks=() if n in quick else pytest.mark.slow) for n in names]


def load(name: str):
    """The shipped problem ``name``, planned by the greedy loop (this module's subject)."""
    problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
    return replace(problem, solver=replace(problem.solver, planner="greedy"))


@pytest.mark.parametrize("name", shipped(FEASIBLE))
def test_shipped_problem_reaches_goal_within_limits(shipped_plan, name):
    plan = shipped_plan(name, "greedy")
    problem = plan.problem
    assert plan.status == "ok"
    feet = plan.footholds
    assert feet[-1, 0] >= problem.gait.goal_x - 1e-12
    assert np.all(problem.terrain.allowed(feet[:, 0]))
    for f in feet:   # every foothold lies on the terrain
        assert problem.terrain.contains_point(f, tol=1e-9), f
    lengths = np.diff(feet[:, 0])
    lo, hi = problem.robot.step_length
    assert np.all(lengths >= lo - 1e-9) and np.all(lengths <= hi + 1e-9), lengths
    for s in plan.steps:
        assert s.back[0] < s.transition.x < s.front[0]
        assert s.cost >= 0.0


@pytest.mark.parametrize("name", shipped(FEASIBLE))
def test_nlp_never_worse_than_grid(name):
    """The NLP's foothold, re-evaluated independently of the search, is feasible, on the
    terrain, inside the window, and no costlier than the best of the grid's whole landscape."""
    plan = instant_plan(name)
    problem = plan.problem
    model = step_model(problem)
    lo, hi = problem.robot.step_length
    for s in plan.steps:
        assert s.nlp is not None
        foot = np.array(s.nlp.to)
        assert problem.terrain.contains_point(foot, tol=1e-9)
        assert lo - 1e-9 <= foot[0] - s.back[0] <= hi + 1e-9
        again = cost_landscape(plan.path, s.back, foot[None], s.v_back, s.v_front, model,
                               front_slopes=[float(problem.terrain.slope(foot[0]))])
        assert again.feasible[0], again.reasons()
        assert again.cost[0] == pytest.approx(s.nlp.cost, rel=1e-9, abs=1e-12)
        grid_costs = [c for c in s.landscape.cost if np.isfinite(c)]
        if problem.gait.progress_weight == 0:   # 1e-9: quadrature agreement between batches
            assert again.cost[0] <= min(grid_costs) * (1 + 1e-9) + 1e-12, (s.index, s.nlp, s.grid)
        assert s.cost == pytest.approx(s.nlp.cost, rel=1e-7, abs=1e-10)


@pytest.mark.slow
def test_nlp_improves_on_the_grid_somewhere(shipped_plan):
    """On paper_fig5d the continuous optimum lies between grid points (a narrow valley of S)."""
    plan = shipped_plan("paper_fig5d", "greedy")
    gains = [s.grid.cost - s.nlp.cost for s in plan.steps]
    assert max(gains) > 1e-3, gains


def _w_curve(path: ComPath, foot, v, x_to):
    """Independent phase curve: scipy's DOP853 on dw/dx at tight tolerance."""
    def rhs(x, w):
        g, dg, d2g = path.derivatives(x)
        return [dw_dx(x, w[0], g, dg, d2g, foot[0], foot[1])]
    return solve_ivp(rhs, (foot[0], x_to), [v * v], method="DOP853", rtol=1e-12, atol=1e-13,
                     dense_output=True)


# the integration of every step at 1e-12 takes over a second on paper_fig5a as well
@pytest.mark.parametrize("name", shipped(FEASIBLE[:4], quick=("flat", "gap")))
def test_transitions_rederived_from_plan_json(name):
    plan = instant_plan(name)
    data = json.loads(plan.to_json())
    path = path_from_dict(data["com_path"])
    for step in data["steps"]:
        p1, p2 = np.array(step["from"]), np.array(step["to"])
        v1, v2 = step["apex_velocity"]
        c1 = _w_curve(path, p1, v1, p2[0])
        c2 = _w_curve(path, p2, v2, p1[0])
        diff = lambda x: c1.sol(x)[0] - c2.sol(x)[0]
        x_tp = brentq(diff, p1[0] + 1e-9, p2[0] - 1e-9, xtol=1e-13)
        assert step["transition"]["x"] == pytest.approx(x_tp, abs=1e-6)
        assert step["transition"]["xdot"] == pytest.approx(np.sqrt(c1.sol(x_tp)[0]), abs=1e-6)
        assert step["transition"]["z"] == pytest.approx(float(path.height(x_tp)), abs=1e-6)


def test_plan_json_round_trip(shipped_plan, tmp_path):
    plan = shipped_plan(FEASIBLE[0], "greedy")
    target = plan.save(tmp_path / "plan.json")
    again = planner.Plan.load(target)
    assert again.to_json() == plan.to_json()


@pytest.mark.slow
@pytest.mark.parametrize("duration", [0.1, 0.0])
def test_same_spec_same_plan_byte_for_byte(shipped_plan, duration):
    problem = planner.load_problem(PROBLEMS_DIR / "step_up.yaml")
    problem = replace(problem, gait=replace(problem.gait, double_support=duration))
    # the session's plan when the file asks this duration
    first = shipped_plan("step_up", "greedy") if duration == load("step_up").gait.double_support \
        else planner.solve(problem, planner="greedy")
    a = first.to_dict()
    b = planner.solve(problem, planner="greedy").to_dict()
    for d in (a, b):
        d.pop("timings")
        for s in d["steps"]:
            s["grid"].pop("seconds")
            s["nlp"].pop("seconds")
        # the default refinement (Newton) refines every step at either duration
        assert all(s["nlp"]["solver"] == "newton" for s in d["steps"])
        d["com_path"].pop("seconds", None)
    assert json.dumps(a) == json.dumps(b)


def test_ipopt_failure_falls_back_to_grid(monkeypatch):
    """A forced NLP failure keeps the grid foothold, warns and records the status."""
    problem = load("step_up")
    problem = replace(problem, solver=replace(problem.solver, foot_solver="ipopt"),
                      gait=replace(problem.gait, double_support=0.0))   # the NLP runs
    from planner.step.foot_nlp import FootholdNLP, FootholdSolution

    def broken(self, *args, **kwargs):
        return FootholdSolution(np.array([np.nan, np.nan]), np.nan, np.nan,
                                "Invalid_Number_Detected", False, 0, 0.0)

    monkeypatch.setattr(FootholdNLP, "solve", broken)
    with pytest.warns(RuntimeWarning, match="Ipopt did not converge"):
        plan = planner.solve(problem)
    assert plan.status == "ok"
    for s in plan.steps:
        assert s.nlp.status == "Invalid_Number_Detected"
        assert s.nlp.used is False
        assert np.allclose(s.front, s.grid.to)
        assert s.warnings


def test_grid_only_search_matches_grid_records():
    problem = load("step_up")
    problem = replace(problem, solver=replace(problem.solver, foot_search="grid"))
    plan = planner.solve(problem)
    for s in plan.steps:
        assert s.nlp is None
        assert np.allclose(s.front, s.grid.to)


def test_flat_path_ties_broken_towards_progress(shipped_plan):
    """S = 0 everywhere on a horizontal straight path: the documented rule takes the longest step."""
    problem = load("flat")
    plan = shipped_plan("flat", "greedy")
    costs = [s.cost for s in plan.steps]
    assert max(costs) < 1e-20
    hi = problem.robot.step_length[1]
    lengths = np.diff(plan.footholds[:, 0])
    assert np.all(lengths[:-1] > hi - problem.solver.grid_step - 1e-9)


@pytest.mark.parametrize("name", INFEASIBLE)
def test_infeasible_problem_raises_with_reason(name):
    with pytest.raises(planner.InfeasibleError) as info:
        planner.solve(load(name))
    assert str(info.value)
