"""The ``nlp`` planner from the dp plan: its default local solver (Newton on the chain of
footholds, tests/planners/test_chain.py has its own tests) and ``solver.foot_solver: ipopt``,
one Ipopt NLP over the whole footstep sequence. The Ipopt NLP knows the paper's instant switch
only: every problem here sets ``gait.double_support: 0``."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import casadi as ca
import numpy as np
import pytest

import planner
from planner.planners import PLANNERS, SequencePlanner
from planner.planners.common import evaluate_step, plan_path, search_terrain, step_model, usable
from planner.problems import PROBLEMS_DIR
from planner.step.sequence_nlp import (
    SequenceNLP,
    SequenceSetup,
    fixed_within,
    repair,
    setup_windows,
    tighten_bounds,
)

#: A curved CoM path over a bump, a few coarse steps (as the dp tests use).
BUMP = {
    "terrain": {"points": [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.08], [0.6, 0.08], [1.5, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.3, "heading": 5, "z": 1.05},
                               {"x": 1.2, "heading": 0, "z": 1.0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.3, "double_support": 0},
    "solver": {"foot_search": "grid", "grid_step": 0.05},
}
#: The bump with a free apex velocity: 3 levels for dp, start and end pinned.
RANGE = {**BUMP, "gait": {**BUMP["gait"], "apex_velocity": [0.8, 1.2], "start_velocity": 1.0,
                          "end_velocity": 0.9, "max_velocity_change": 0.15,
                          "transition_window": [0.3, 0.7]},
         "solver": {**BUMP["solver"], "velocity_levels": 3}}


@cache
def bump_path():
    return plan_path(planner.load_problem(BUMP), 0.0)


def ipopt(problem):
    """The problem with the whole-sequence Ipopt NLP as the nlp planner's solver."""
    return replace(problem, solver=replace(problem.solver, foot_solver="ipopt"))


def plans(spec_name: str, foot_solver: str = "ipopt"):
    """:func:`_plans`, cached by both arguments."""
    return _plans(spec_name, foot_solver)


@cache
def _plans(spec_name: str, foot_solver: str):
    """(problem, dp plan, nlp plan) of a shipped problem or of BUMP / RANGE, the nlp plan by
    ``foot_solver`` (``ipopt``: the whole-sequence NLP; ``newton``: the default)."""
    if spec_name in ("BUMP", "RANGE"):
        problem = planner.load_problem(BUMP if spec_name == "BUMP" else RANGE)
        path = bump_path()
    else:
        problem = planner.load_problem(PROBLEMS_DIR / f"{spec_name}.yaml")
        problem = replace(problem, gait=replace(problem.gait, double_support=0.0))
        path = plan_path(problem, 0.0)
    problem = replace(problem, solver=replace(problem.solver, foot_solver=foot_solver))
    return (problem, planner.solve(problem, planner="dp", path_plan=path),
            planner.solve(problem, planner="nlp", path_plan=path))


def total(plan) -> float:
    return sum(s.cost for s in plan.steps) + plan.problem.gait.step_weight * len(plan.steps)


def certified(plan) -> None:
    report = planner.verify_plan(plan)
    failed = {k: c for k, c in report["checks"].items() if c["enforced"] and not c["ok"]}
    assert report["ok"], failed


def test_registered():
    assert PLANNERS["nlp"] is SequencePlanner


@pytest.mark.parametrize("name", ["BUMP", "step_up",
                                  pytest.param("paper_fig5a", marks=pytest.mark.slow),
                                  pytest.param("paper_fig5d", marks=pytest.mark.slow),
                                  pytest.param("rough", marks=pytest.mark.slow)])
@pytest.mark.parametrize("foot_solver", ["newton", "ipopt"])
def test_never_worse_than_dp_and_certified(name, foot_solver):
    _, dp, nlp = plans(name, foot_solver)
    assert nlp.ok and nlp.planner == "nlp"
    assert len(nlp.steps) == len(dp.steps)
    assert total(nlp) <= total(dp)
    head = "whole-sequence NLP" if foot_solver == "ipopt" else "Newton on dp's footholds"
    assert nlp.message.startswith(head)
    certified(nlp)


@pytest.mark.parametrize("name", ["BUMP", "step_up", pytest.param("paper_fig5d",
                                                                  marks=pytest.mark.slow)])
@pytest.mark.parametrize("foot_solver", ["newton", "ipopt"])
def test_no_one_millimetre_move_lowers_the_total(name, foot_solver):
    """Every foothold moved 1 mm either way along the terrain, the others and the velocities
    kept (the transitions found again): where feasible, the total never drops."""
    problem, _, plan = plans(name, foot_solver)
    terrain = search_terrain(problem, plan.path)
    model = replace(step_model(problem), phase="exact", transition="root")
    feet = plan.footholds
    v = [plan.steps[0].v_back] + [s.v_front for s in plan.steps]
    n, goal = len(plan.steps), problem.gait.goal_x
    tol = 1e-9 * max(1.0, total(plan))
    tried = 0
    for k in range(1, n + 1):
        for d in (-1e-3, 1e-3):
            x = feet[k, 0] + d
            if not terrain.allowed(x) or (k == n) != (x >= goal - 1e-12):
                continue
            moved = np.array([x, float(terrain.height(x))])
            old = new = 0.0
            lands = []
            for j in (k, k + 1):
                if j > n:
                    continue
                back = moved if j == k + 1 else feet[j - 1]
                front = moved if j == k else feet[j]
                lands.append(evaluate_step(plan.path, terrain, back, front, v[j - 1], v[j], model))
                old += plan.steps[j - 1].cost
                new += float(lands[-1].cost[0])
            if all(usable(land) for land in lands):
                tried += 1
                assert new >= old - tol, (k, d, new - old)
    assert tried >= n


def test_velocity_range_bounds_change_window_and_pins():
    problem, dp, plan = plans("RANGE")
    gait = problem.gait
    assert total(plan) <= total(dp)
    v = np.array([plan.steps[0].v_back] + [s.v_front for s in plan.steps])
    lo, hi = gait.velocity_range
    assert np.all(v >= lo - 1e-12) and np.all(v <= hi + 1e-12)
    assert np.max(np.abs(np.diff(v))) <= gait.max_velocity_change + 1e-12
    assert v[0] == gait.start_velocity and v[-1] == gait.end_velocity
    a, b = gait.transition_bounds
    for s in plan.steps:
        frac = (s.transition.x - s.back[0]) / s.length
        assert a - 1e-9 <= frac <= b + 1e-9
        assert s.v_back == v[s.index - 1] and s.v_front == v[s.index]
    for a_step, b_step in zip(plan.steps[:-1], plan.steps[1:]):
        assert np.array_equal(a_step.front, b_step.back)
    certified(plan)


def test_failed_nlp_keeps_the_dp_plan_and_says_why(monkeypatch):
    class OneIteration(SequencePlanner):
        max_iter = 1

    _, dp, _ = plans("BUMP")
    monkeypatch.setitem(PLANNERS, "nlp", OneIteration)
    problem = ipopt(planner.load_problem(BUMP))
    with pytest.warns(RuntimeWarning, match="Maximum_Iterations_Exceeded"):
        plan = planner.solve(problem, planner="nlp", path_plan=bump_path())
    assert plan.ok and plan.planner == "nlp"
    assert np.array_equal(plan.footholds, dp.footholds)
    assert total(plan) == total(dp)
    assert "Maximum_Iterations_Exceeded" in plan.message and "kept the warm start" in plan.message
    assert any("Maximum_Iterations_Exceeded" in w for w in plan.warnings)
    assert plan.timings["nlp"] > 0
    certified(plan)


def test_status_and_time_recorded():
    _, _, plan = plans("BUMP")
    assert "Solve_Succeeded" in plan.message or "Solved_To_Acceptable_Level" in plan.message
    assert "iterations" in plan.message
    assert plan.timings["nlp"] > 0


def test_level_path_is_not_refined():
    """S >= 0 and every dp step costs 0 on a level path: the NLP has nothing to gain."""
    problem = planner.load_problem(PROBLEMS_DIR / "flat.yaml")
    problem = replace(problem, gait=replace(problem.gait, goal_x=problem.gait.first_foot + 0.5))
    plan = planner.solve(problem, planner="nlp")
    assert plan.ok and "not run" in plan.message


def _near_dp(dp, rng):
    """Footholds, transitions and velocities near the dp plan's, for the derivative checks."""
    n = len(dp.steps)
    feet = np.array([s.front[0] for s in dp.steps]) + rng.uniform(-0.01, 0.01, n)
    tps = np.array([s.transition.x for s in dp.steps]) + rng.uniform(-0.01, 0.01, n)
    return feet, tps, 1.0 + rng.uniform(-0.1, 0.1, n + 1)


def test_assembled_derivatives_equal_casadis_own():
    """The gradient, Jacobian and Hessian assembled from the steps' 5-variable Functions equal
    CasADi's automatic derivatives of the same objective and constraints."""
    problem, dp, _ = plans("BUMP")
    path = bump_path().path
    model = step_model(problem)
    rng = np.random.default_rng(3)
    feet, tps, v = _near_dp(dp, rng)
    n = len(feet)
    setup = _bump_setup(problem, dp, feet, tps, v, np.tile([0.8, 1.2], (n + 1, 1)), 0.15)
    sigma0, _, k0, pieces = setup_windows(path, setup)
    nlp = SequenceNLP(tuple(int(q) for q in pieces), model.nodes, model.nlp_limits, model.cost)
    p = nlp.parameters(path, setup, sigma0, k0)
    idx, s = path.locate(np.concatenate([feet, tps]))
    x0 = np.concatenate([idx + s, v])
    x = ca.MX.sym("x", len(x0))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", nlp.n_step_rows + n)
    costs, g = nlp.evaluate(x, p)
    f = 0.5 * ca.sum1(costs)
    lam = rng.normal(size=lam_g.numel())
    ref_grad = ca.Function("r", [x], [ca.gradient(f, x)])(x0)
    ref_jac = ca.Function("r", [x], [ca.jacobian(g, x)])(x0)
    ref_hess = ca.Function("r", [x, lam_f, lam_g],
                           [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])])(x0, 0.7, lam)
    grad = nlp.grad_f(x0, p)[1]
    jac = nlp.jac_g(x0, p)[1]
    hess = nlp.hess_lag(x0, p, 0.7, lam)
    for mine, ref in ((grad, ref_grad), (jac, ref_jac), (hess, ref_hess)):
        mine, ref = np.array(ca.densify(mine)), np.array(ca.densify(ref))
        assert np.allclose(mine, ref, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(ref).max()))


def test_bounds_tightened_by_the_step_window_and_repair():
    b = tighten_bounds(0.0, np.array([[0.0, 1.0], [0.0, 1.0]]), (0.1, 0.3), np.array([0.2, 0.4]))
    assert np.allclose(b, [[0.1, 0.3], [0.2, 0.6]])
    setup = SequenceSetup(np.zeros(2), 0.0, np.zeros((2, 2)), np.array([[0.0, 1.0], [0.0, 1.0]]),
                          np.tile([0.5, 1.0], (3, 1)), 0.1, (0.1, 0.3), np.array([0.3, 0.6]),
                          np.array([0.15, 0.45]), np.full(3, 0.7))
    x, v = repair(setup, np.array([0.3 + 1e-9, 0.6 + 2e-9]), np.array([0.7, 0.8 + 1e-10, 0.9]))
    assert x[0] == 0.3 and x[1] == 0.3 + 0.3
    assert abs(v[1] - v[0]) <= 0.1 and abs(v[2] - v[1]) <= 0.1 + 1e-15


def test_threads_solve_alike():
    """Each thread builds its own NLP (CasADi solvers are not thread-safe)."""
    from concurrent.futures import ThreadPoolExecutor
    problem = ipopt(planner.load_problem(BUMP))

    def run(_):
        return planner.solve(problem, planner="nlp", path_plan=bump_path()).footholds

    with ThreadPoolExecutor(2) as pool:
        a, b = pool.map(run, range(2))
    _, _, plan = plans("BUMP")
    assert np.array_equal(a, plan.footholds) and np.array_equal(b, plan.footholds)


def test_window_landscapes_are_each_steps_own():
    """The landscapes a plan shows of its steps, evaluated together: each step's window, its
    costs and reasons to rounding, as evaluated alone."""
    from planner.planners.common import Context
    from planner.planners.sequence import window_landscapes
    from planner.step.grid import candidate_feet
    from planner.step.landscape import cost_landscape
    problem, _, plan = plans("RANGE")
    ctx = Context(problem, "nlp", plan.path, None, step_model(problem), None, None, 0.0)
    backs = np.array([s.back for s in plan.steps] + [[0.31, 0.08], [5.0, 0.0]])
    v1 = [s.v_back for s in plan.steps] + [1.0, 1.0]
    v2 = [s.v_front for s in plan.steps] + [0.9, 1.0]
    got = window_landscapes(ctx, backs, v1, v2)
    assert len(got) == len(backs) and len(got[-1]) == 0      # past the terrain: none
    for back, a, b, land in zip(backs, v1, v2, got):
        feet, slopes = candidate_feet(ctx.terrain, back[0], problem.robot.step_length,
                                      problem.solver.grid_step)
        if not len(feet):
            assert len(land) == 0
            continue
        one = cost_landscape(plan.path, back, feet, a, b, ctx.model,
                             back_slope=float(ctx.terrain.slope(back[0])), front_slopes=slopes)
        np.testing.assert_array_equal(land.x, feet[:, 0])
        np.testing.assert_array_equal(land.z, feet[:, 1])
        np.testing.assert_array_equal(land.reason, one.reason)
        np.testing.assert_allclose(land.cost, one.cost, rtol=1e-12, atol=1e-15)


def _bump_setup(problem, dp, feet, tps, v, v_bounds, max_dv):
    path = bump_path().path
    terrain = search_terrain(problem, path)
    lines = np.array([[terrain.slope(x), terrain.height(x) - terrain.slope(x) * x] for x in feet])
    return SequenceSetup(dp.first_foot, float(terrain.slope(dp.first_foot[0])), lines,
                         np.column_stack([feet - 0.02, feet + 0.02]), v_bounds, max_dv,
                         (0.15, 0.35), feet, tps, v, 0.5)


def test_given_velocities_are_parameters_with_the_same_derivatives():
    """With every apex velocity given, the NLP's variables are the footholds and transitions:
    its assembled derivatives equal CasADi's own, and those of the NLP with the velocities as
    variables fixed by equal bounds."""
    problem, dp, _ = plans("BUMP")
    path = bump_path().path
    model = step_model(problem)
    rng = np.random.default_rng(5)
    feet, tps, v = _near_dp(dp, rng)
    n = len(feet)
    setup = _bump_setup(problem, dp, feet, tps, v, np.column_stack([v, v]), None)
    assert fixed_within(setup)
    assert not fixed_within(replace(setup, max_dv=1e-3))
    assert not fixed_within(replace(setup, v_bounds=np.tile([0.8, 1.2], (n + 1, 1))))
    sigma0, _, k0, pieces = setup_windows(path, setup)
    pieces = tuple(int(q) for q in pieces)
    fixed = SequenceNLP(pieces, model.nodes, model.nlp_limits, model.cost,
                        free_velocities=False)
    free = SequenceNLP(pieces, model.nodes, model.nlp_limits, model.cost)
    p, p_free = fixed.parameters(path, setup, sigma0, k0), free.parameters(path, setup, sigma0, k0)
    idx, s = path.locate(np.concatenate([feet, tps]))
    x0 = idx + s
    x = ca.MX.sym("x", len(x0))
    lam_g = ca.MX.sym("lam_g", fixed.n_step_rows)
    lam_f = ca.MX.sym("lam_f")
    costs, g = fixed.evaluate(x, p)
    f = 0.5 * ca.sum1(costs)
    lam = rng.normal(size=lam_g.numel())
    refs = (ca.Function("r", [x], [ca.gradient(f, x)])(x0),
            ca.Function("r", [x], [ca.jacobian(g, x)])(x0),
            ca.Function("r", [x, lam_f, lam_g],
                        [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])])(x0, 0.7, lam))
    xv = np.concatenate([x0, v])
    lam_free = np.concatenate([lam, np.zeros(n)])
    m = 2 * n
    others = (np.array(free.grad_f(xv, p_free)[1])[:m],
              np.array(ca.densify(free.jac_g(xv, p_free)[1]))[:fixed.n_step_rows, :m],
              np.array(ca.densify(free.hess_lag(xv, p_free, 0.7, lam_free)))[:m, :m])
    mine = (fixed.grad_f(x0, p)[1], fixed.jac_g(x0, p)[1], fixed.hess_lag(x0, p, 0.7, lam))
    for a, ref, other in zip(mine, refs, others):
        a, ref = np.array(ca.densify(a)), np.array(ca.densify(ref))
        assert np.allclose(a, ref, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(ref).max()))
        np.testing.assert_allclose(a, other, rtol=1e-12, atol=1e-12 * np.abs(other).max())
    np.testing.assert_allclose(fixed.step_costs(x0, p), free.step_costs(xv, p_free), rtol=1e-14)
    solved, solved_free = fixed.solve(path, setup), free.solve(path, setup)
    assert solved.status == solved_free.status and solved.iterations == solved_free.iterations
    np.testing.assert_allclose(solved.feet, solved_free.feet, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(solved.velocities, v)


def test_steps_evaluated_together_are_each_steps_own_record():
    """The exact records of a plan's steps: refined one step at a time they are evaluate_step's
    bit for bit, refined together the same to rounding (an infeasible step stays infeasible)."""
    from planner.planners.common import evaluate_steps
    problem, _, plan = plans("BUMP")
    terrain = search_terrain(problem, plan.path)
    model = replace(step_model(problem), phase="exact", transition="root")
    feet = np.vstack([plan.footholds, [[plan.footholds[-1, 0] + 0.01, 0.0]]])   # too short
    v = np.array([plan.steps[0].v_back] + [s.v_front for s in plan.steps] + [1.0])
    one = [evaluate_step(plan.path, terrain, a, b, v1, v2, model)
           for a, b, v1, v2 in zip(feet[:-1], feet[1:], v[:-1], v[1:])]
    apart = evaluate_steps(plan.path, terrain, feet[:-1], feet[1:], v[:-1], v[1:], model)
    together = evaluate_steps(plan.path, terrain, feet[:-1], feet[1:], v[:-1], v[1:], model,
                              together=True)
    assert [usable(x) for x in one] == [True] * len(plan.steps) + [False]
    for a, b, c in zip(one, apart, together):
        assert usable(a) == usable(b) == usable(c)
        assert a.reason.tolist() == b.reason.tolist() == c.reason.tolist()
        assert a.cost.tobytes() == b.cost.tobytes()
        assert a.transitions.x.tobytes() == b.transitions.x.tobytes()
        if usable(a):
            np.testing.assert_allclose(c.cost, a.cost, rtol=1e-12)
            np.testing.assert_allclose(c.transitions.x, a.transitions.x, rtol=0, atol=1e-12)
            np.testing.assert_allclose(c.transitions.t_back, a.transitions.t_back, atol=1e-12)
            assert c.back_stance is not None and c.front_stance is not None
