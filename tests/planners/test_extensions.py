"""The extension points as a user meets them: a cost, a limit and a planner of one's own, each
plugged in through ``planner.solve`` without touching the loop, the landscape or the NLP (the
examples of docs/guide.md, "Extending", are the ones tested here)."""

from __future__ import annotations

import importlib.util
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.model.reasons import FIRST_USER_CODE
from planner.planners.base import PLANNERS, UnknownPlannerError
from planner.problems import shipped_problem
from planner.step.foot_nlp import FootholdNLP

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # dataclasses look their module up while executing
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def custom():
    return _example("custom_cost")


@pytest.fixture(scope="module")
def fig5d():
    problem = planner.load_problem(shipped_problem("paper_fig5d"))
    return problem, planner.plan_com_path(problem.terrain, problem.robot, problem.com_path,
                                          gait=problem.gait)


# -- a cost -----------------------------------------------------------------------------------
def _vertical_speed_by_quadrature(path, back, front, v1, v2, x_tp, n=4001):
    """Independent value of the integral of zd^2 dx: dense trapezoid on ODE solutions."""
    from scipy.integrate import solve_ivp
    from planner.model.dynamics import dw_dx

    def w_curve(foot, v, x_end):
        def rhs(x, w):
            z, dz, d2z = (float(a) for a in path.derivatives(x))
            return [dw_dx(x, w[0], z, dz, d2z, foot[0], foot[1])]
        xs = np.linspace(foot[0], x_end, n)
        sol = solve_ivp(rhs, (foot[0], x_end), [v**2], t_eval=xs, rtol=1e-12, atol=1e-14)
        return xs, sol.y[0]

    total = 0.0
    for foot, v in ((back, v1), (front, v2)):
        xs, w = w_curve(foot, v, x_tp)
        _, dz, _ = path.derivatives(xs)
        f = dz**2 * w
        total += abs(float(np.sum(0.5 * (xs[1:] - xs[:-1]) * (f[1:] + f[:-1]))))
    return total


@pytest.mark.slow
def test_a_custom_cost_drives_the_plan_and_its_nlp(custom, fig5d):
    problem, path_plan = fig5d
    cost = custom.VerticalSpeedCost()
    plan = planner.solve(problem, path_plan=path_plan, cost=cost)
    default = planner.solve(problem, path_plan=path_plan)
    assert plan.ok and plan.verify().verification["ok"]
    assert not np.array_equal(plan.footholds, default.footholds)      # the cost changed the gait
    for s in plan.steps:
        # the recorded cost is the user's cost, re-derived here independently
        ref = _vertical_speed_by_quadrature(plan.path, s.back, s.front, s.v_back, s.v_front,
                                            s.transition.x)
        assert s.cost == pytest.approx(ref, rel=1e-3)
        assert s.nlp is not None and s.nlp.cost <= s.grid.cost * (1 + 1e-12) + 1e-15


def test_the_symbolic_form_of_a_custom_cost_matches_its_numeric_form(custom, bump_path):
    cost = custom.VerticalSpeedCost()
    back, line = np.array([0.0, 0.0]), (0.02, 0.0)
    xs = np.linspace(0.4, 1.0, 5)
    feet = np.stack([xs, line[0] * xs], axis=1)
    land = planner.cost_landscape(bump_path, back, feet, 1.0, 1.0,
                                  planner.StepModel(cost=cost, subdivide=8))
    nlp = FootholdNLP(2, nodes=20, cost=cost)
    p, k0 = nlp.parameters(bump_path, back, 1.0, 1.0, line)
    for i, x in enumerate(xs):
        u2 = float(np.sum(bump_path.locate(x))) - k0
        value = float(nlp.evaluate([u2, float(land.transitions.sigma[i]) - k0], p)[0])
        # both are trapezoid rules, on different nodes: they agree to the rule's accuracy
        assert value == pytest.approx(land.cost[i], rel=2e-3)


def test_a_cost_without_symbolic_form_searches_the_grid_only(custom, fig5d):
    """Ipopt needs the symbolic form: without one it warns and the grid alone decides."""
    problem, path_plan = fig5d
    problem = replace(problem, solver=replace(problem.solver, foot_solver="ipopt"))
    with pytest.warns(RuntimeWarning, match="no symbolic form"):
        plan = planner.solve(problem, path_plan=path_plan, cost=custom.PeakVerticalAcceleration())
    assert plan.ok and all(s.nlp is None and s.grid is not None for s in plan.steps)
    assert any("no symbolic form" in w for w in plan.warnings)
    for s in plan.steps:   # each step is the grid's best under the user's cost
        finite = np.isfinite(s.landscape.cost)
        assert s.grid.cost == pytest.approx(np.min(s.landscape.cost[finite]))


def test_the_newton_refinement_needs_only_the_numeric_cost(custom, fig5d):
    """The default refinement minimises the user's cost as the grid does: no warning, and
    never worse than the grid (the record re-evaluates this node-based cost at a finer
    resolution, so its value differs from the search's)."""
    problem, path_plan = fig5d
    cost = custom.PeakVerticalAcceleration()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        plan = planner.solve(problem, path_plan=path_plan, cost=cost)
    assert plan.ok and not plan.warnings
    for s in plan.steps:
        assert s.nlp is not None and s.nlp.solver == "newton"
        assert s.nlp.cost <= s.grid.cost and np.isfinite(s.cost)
        assert s.nlp.used == (s.nlp.cost < s.grid.cost)


# -- a limit ----------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_user_limit_rejects_candidates_with_its_own_reason(custom, fig5d):
    problem, path_plan = fig5d
    cap = custom.NormalForceCap(1.014 * planner.G)
    plan = planner.solve(problem, path_plan=path_plan, limits=[cap]).verify()
    rejected = np.concatenate([s.landscape.reason for s in plan.steps])
    assert np.count_nonzero(rejected == FIRST_USER_CODE) > 0
    check = plan.verification["checks"]["limit:NormalForceCap"]
    assert check["enforced"] and check["ok"] and check["value"] <= cap.tolerance
    # the same plan certified against a tighter cap fails that check
    tighter = planner.verify_plan(plan, limits=[custom.NormalForceCap(1.0 * planner.G)])
    assert not tighter["ok"] and not tighter["checks"]["limit:NormalForceCap"]["ok"]


def test_an_infeasible_user_limit_names_itself_and_its_hint(custom, fig5d):
    problem, path_plan = fig5d
    with pytest.raises(planner.InfeasibleError) as err:
        planner.solve(problem, path_plan=path_plan,
                      limits=[custom.NormalForceCap(0.9 * planner.G)])
    text = str(err.value)
    assert "normal force above the cap" in text and "raise the force cap" in text
    assert err.value.partial.status == "infeasible"


def test_the_nlp_takes_a_limits_numbers_as_parameters(custom, bump_path):
    cap = custom.NormalForceCap(12.0)
    nlp = FootholdNLP(2, nodes=12, limits=(planner.Unilateral(), cap))
    p_built, _ = nlp.parameters(bump_path, [0.0, 0.0], 1.0, 1.0, (0.0, 0.0))
    p_other, _ = nlp.parameters(bump_path, [0.0, 0.0], 1.0, 1.0, (0.0, 0.0),
                                limits=(planner.Unilateral(), custom.NormalForceCap(11.0)))
    assert p_built[-1] == 12.0 and p_other[-1] == 11.0
    assert np.array_equal(p_built[:-1], p_other[:-1])
    with pytest.raises(ValueError, match="differ from the NLP"):
        nlp.parameters(bump_path, [0.0, 0.0], 1.0, 1.0, (0.0, 0.0), limits=(cap,))


# -- a terrain --------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_registered_generator_is_usable_from_a_spec():
    module = _example("custom_terrain")
    assert planner.GENERATORS["sine"] is module.sine
    plan = module.main()
    terrain = plan.problem.terrain
    xs = terrain.vertices_x
    np.testing.assert_allclose(terrain.height(xs), 0.08 * np.sin(2 * np.pi * xs / 1.6), atol=1e-15)
    assert plan.ok and plan.verification["ok"]
    assert np.all(terrain.contains_point(plan.footholds))
    bad = dict(module.SPEC, terrain=dict(module.SPEC["terrain"], amplitud=0.1))
    with pytest.raises(planner.SpecError, match="terrain.amplitud"):
        planner.load_problem(bad)
    del planner.GENERATORS["sine"]


# -- a planner --------------------------------------------------------------------------------
def test_a_registered_planner_plans_and_certifies():
    module = _example("custom_planner")
    assert PLANNERS["farthest"] is module.FarthestStepPlanner
    problem = planner.load_problem(shipped_problem("step_up"))
    plan = planner.solve(problem, planner="farthest").verify()
    greedy = planner.solve(problem, planner="greedy")
    assert plan.ok and plan.verification["ok"]
    assert len(plan.steps) < len(greedy.steps)
    for s in plan.steps:   # each step is the farthest feasible grid candidate
        feasible = np.isfinite(s.landscape.cost)
        assert s.front[0] == pytest.approx(np.max(s.landscape.x[feasible]), abs=1e-12)


def test_an_unknown_planner_is_a_clear_error():
    problem = planner.load_problem(shipped_problem("flat"))
    with pytest.raises(UnknownPlannerError, match="greedy"):
        planner.solve(problem, planner="no-such-planner")


@pytest.mark.slow
def test_examples_run_as_scripts(custom):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        plans = custom.main()
    assert {p.verify().verification["ok"] for p in plans.values()} == {True}


def test_every_added_limit_is_certified_even_of_one_class_or_built_in(custom, shipped_plan):
    plan = shipped_plan("paper_fig5d")
    G = planner.G
    report = planner.verify_plan(plan, limits=[custom.NormalForceCap(1.0 * G),
                                               custom.NormalForceCap(5.0 * G)])
    assert not report["ok"]
    assert not report["checks"]["limit:NormalForceCap"]["ok"]
    assert report["checks"]["limit:NormalForceCap#2"]["ok"]
    short = planner.verify_plan(plan, limits=[planner.LegLength(0.5)])
    assert not short["ok"] and not short["checks"]["limit:LegLength"]["ok"]
    assert planner.verify_plan(plan, limits=[planner.LegLength(5.0)])["ok"]


def test_compare_uses_the_plans_own_cost_and_skips_steps_without_nlp(custom, fig5d):
    from planner.planners.compare import compare_plan

    problem, path_plan = fig5d
    plan = planner.solve(problem, path_plan=path_plan, cost=custom.VerticalSpeedCost())
    rows = compare_plan(plan, measure_spacing=False)
    assert [r.step for r in rows] == [s.index for s in plan.steps]
    assert all(r.grid_cost == s.grid.cost for r, s in zip(rows, plan.steps))
    first = compare_plan(replace(plan, steps=plan.steps[:1]))[0]   # the user cost's own grid
    assert first.matched and first.matching_spacing is not None
    grid_only = replace(problem, solver=replace(problem.solver, foot_search="grid"))
    assert compare_plan(planner.solve(grid_only, path_plan=path_plan), False) == []
    reloaded = planner.Plan.from_dict(plan.to_dict())
    with pytest.raises(ValueError, match="vertical_speed"):
        compare_plan(reloaded)


def test_a_foothold_nlp_built_for_another_cost_is_refused(custom, fig5d):
    problem, path_plan = fig5d
    other = FootholdNLP(2, nodes=12)                      # the strain energy's
    with pytest.raises(ValueError, match="built for the cost StrainEnergy"):
        planner.solve(problem, path_plan=path_plan, nlp=other, cost=custom.VerticalSpeedCost())
