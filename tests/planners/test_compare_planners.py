"""The planners side by side (planner/planners/compare.py compare_planners): one CoM path shared
by every variant, a typed row each, unregistered planners skipped, failures kept as rows."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

import planner
import planner.planners as planners
import planner.planners.compare as compare
from planner.errors import SpecError
from planner.planners.base import PLANNERS, register_planner
from planner.planners.compare import VARIANTS, Variant, compare_planners
from planner.planners.greedy import GreedyPlanner
from planner.results.records import PlannerRow
from planner.results.report import planner_table
from planner.results.serialize import planner_row_from_dict, planner_row_to_dict
from planner.overrides import apply_overrides

PROBLEMS = Path(__file__).resolve().parents[2] / "planner" / "problems"
GREEDY = (Variant("greedy-grid", "greedy", "grid"), Variant("greedy-nlp", "greedy", "nlp"))


def _short_step_up():
    """step_up up to x = 0.4 m on a 1 cm grid: a few curved steps, under a second per plan; the
    instant switch (the greedy-nlp variants refine footholds only there)."""
    raw = yaml.safe_load((PROBLEMS / "step_up.yaml").read_text())
    raw = apply_overrides(raw, ["gait.goal_x=0.4", "solver.grid_step=0.01",
                                "gait.double_support=0"])
    return planner.load_problem(raw, source=PROBLEMS / "step_up.yaml")


@pytest.fixture(scope="module")
def short():
    return _short_step_up()


@pytest.fixture(scope="module")
def greedy_pair(short):
    """The two greedy variants and an unregistered one, compared on ``short``."""
    seen = []
    result = compare_planners(short, GREEDY + (Variant("ghost", "no-such-planner"),),
                              progress=seen.append)
    return result, seen


@pytest.fixture
def registered():
    added = []

    def add(cls):
        assert cls.name not in PLANNERS
        added.append(cls.name)
        return register_planner(cls)

    yield add
    for name in added:
        PLANNERS.pop(name, None)


def test_one_row_per_variant_in_order_with_progress(greedy_pair):
    result, seen = greedy_pair
    assert [r.label for r in result.rows] == ["greedy-grid", "greedy-nlp", "ghost"]
    assert [r.label for r in seen] == ["greedy-grid", "greedy-nlp", "ghost"]
    assert all(isinstance(r, PlannerRow) for r in result.rows)
    grid, nlp, ghost = result.rows
    assert (grid.planner, grid.foot_search, nlp.foot_search) == ("greedy", "grid", "nlp")
    assert grid.ok and nlp.ok and grid.certified is not None and grid.seconds > 0


def test_an_unregistered_planner_is_skipped_with_a_note(greedy_pair):
    ghost = greedy_pair[0].rows[2]
    assert ghost.status == "skipped" and not ghost.ok
    assert "no planner 'no-such-planner' is registered" in ghost.message
    assert "greedy" in ghost.message
    assert ghost.total_cost is None and ghost.ratio is None and ghost.footholds == ()
    assert greedy_pair[0].plans["ghost"] is None


def test_the_path_is_planned_once_and_shared(short, monkeypatch):
    calls = []
    plan_once = compare.plan_path

    def counted(problem, started):
        calls.append(problem.name)
        return plan_once(problem, started)

    def never(*args, **kwargs):
        raise AssertionError("a variant planned the CoM path again")

    monkeypatch.setattr(compare, "plan_path", counted)
    monkeypatch.setattr(planners, "plan_path", never)
    result = compare_planners(short, GREEDY[:1])
    assert calls == ["step_up"]
    assert result.plans["greedy-grid"].path is result.path and result.path_seconds > 0


def test_a_given_path_plan_is_reused(short, greedy_pair, monkeypatch):
    monkeypatch.setattr(compare, "plan_path", lambda *a: pytest.fail("planned again"))
    path = greedy_pair[0].path
    result = compare_planners(short, GREEDY[:1], path_plan=path)
    assert result.plans["greedy-grid"].path is path
    assert result.rows[0].total_cost == greedy_pair[0].rows[0].total_cost


def test_measures_come_from_the_plan(greedy_pair):
    result = greedy_pair[0]
    for row in result.rows[:2]:
        plan = result.plans[row.label]
        assert row.steps == len(plan.steps) and row.total_cost == plan.total_cost
        duration = sum(s.transition.t_back + s.transition.t_front for s in plan.steps)
        distance = plan.footholds[-1][0] - plan.footholds[0][0]
        assert row.duration == pytest.approx(duration, rel=1e-15)
        assert row.distance == pytest.approx(distance, rel=1e-15)
        assert row.mean_speed == pytest.approx(distance / duration, rel=1e-15)
        assert 0.5 < row.mean_speed < 1.5              # about the apex velocity, 1 m/s
        assert np.allclose(row.footholds, plan.footholds, rtol=0, atol=0)
        assert row.step_costs == tuple(s.cost for s in plan.steps)
        assert plan.problem.solver.planner == row.planner
        assert plan.problem.solver.foot_search == row.foot_search


def test_ratio_to_the_best(greedy_pair):
    grid, nlp = greedy_pair[0].rows[:2]
    best = min(grid.total_cost, nlp.total_cost)
    assert grid.ratio == pytest.approx(grid.total_cost / best, rel=1e-15)
    assert nlp.ratio == pytest.approx(nlp.total_cost / best, rel=1e-15)
    assert min(grid.ratio, nlp.ratio) == 1.0
    assert greedy_pair[0].best.total_cost == best
    # on this problem the NLP search is strictly better than the 1 cm grid
    assert nlp.total_cost < grid.total_cost and greedy_pair[0].best.label == "greedy-nlp"


def test_ratio_ties_like_the_selection_and_is_undefined_against_zero():
    assert compare._ratio(0.0, 0.0) == 1.0
    assert compare._ratio(3e-29, 1e-30) == 1.0          # both 0 to the method's accuracy
    assert compare._ratio(1.0 + 1e-10, 1.0) == 1.0      # a tie, as in the selection
    assert compare._ratio(1e-3, 0.0) is None
    assert compare._ratio(1e-3, -1.0) is None
    assert compare._ratio(2.0, 1.0) == 2.0
    assert compare._ratio(None, 1.0) is None


def test_flat_ground_costs_nothing_and_every_ratio_is_one():
    problem = planner.load_problem(PROBLEMS / "flat.yaml")
    problem = replace(problem, solver=replace(problem.solver, grid_step=0.02))
    rows = compare_planners(problem, GREEDY[:1] + (Variant("again", "greedy", "grid"),)).rows
    assert all(abs(r.total_cost) < 1e-20 for r in rows)
    assert [r.ratio for r in rows] == [1.0, 1.0]


def test_an_infeasible_planner_is_a_row_with_its_message_and_partial_steps(short, registered):
    @registered
    class StopsAfterTwo(GreedyPlanner):
        name = "stops-after-two"
        uses_foothold_nlp = False

        def plan(self, ctx):
            inner = ctx.progress

            def progress(i, step):
                if inner is not None:
                    inner(i, step)
                if i == 2:
                    raise ctx.fail("step 3: gave up on purpose; nothing to fix", step=3)
            ctx.progress = progress
            return super().plan(ctx)

    result = compare_planners(short, (Variant("greedy-grid", "greedy", "grid"),
                                      Variant("quitter", "stops-after-two", "grid")))
    grid, quitter = result.rows
    assert grid.ok and quitter.status == "infeasible"
    assert "gave up on purpose" in quitter.message
    assert quitter.steps == 2 and len(quitter.footholds) == 3 and len(quitter.step_costs) == 2
    assert quitter.total_cost is None and quitter.ratio is None and quitter.certified is None
    assert grid.ratio == 1.0                      # the best among the rows that planned
    assert result.plans["quitter"].status == "infeasible"


def test_a_planner_that_refuses_the_spec_is_a_refused_row(short, registered):
    @registered
    class Picky(GreedyPlanner):
        name = "picky"
        uses_foothold_nlp = False

        def plan(self, ctx):
            raise SpecError("needs a range; set gait.apex_velocity to [v_min, v_max]",
                            source=ctx.problem.source, field="gait.apex_velocity")

    row = compare_planners(short, (Variant("picky", "picky", "grid"),)).rows[0]
    assert row.status == "refused" and "gait.apex_velocity" in row.message
    assert row.footholds == () and row.seconds >= 0


def test_the_default_variants_and_the_registry():
    labels = [v.label for v in VARIANTS]
    assert labels == ["greedy-grid", "greedy-nlp", "greedy-ipopt", "dp", "nlp"]
    assert [v.planner for v in VARIANTS] == ["greedy", "greedy", "greedy", "dp", "nlp"]
    assert VARIANTS[0].foot_search == "grid" and VARIANTS[1].foot_search == "nlp"
    assert (VARIANTS[1].foot_solver, VARIANTS[2].foot_search, VARIANTS[2].foot_solver) == \
        ("newton", "nlp", "ipopt")
    assert VARIANTS[3].foot_search is None and VARIANTS[4].foot_search is None   # the spec's


def test_the_ipopt_reference_row_beside_the_newton_one(short):
    """greedy-nlp refines with Newton steps, greedy-ipopt with Ipopt: each plan's records name
    its solver, both are certified, and their totals agree to the selection's accuracy."""
    result = compare_planners(short, VARIANTS[1:3])
    newton, ipopt = result.rows
    assert newton.ok and ipopt.ok and newton.certified and ipopt.certified
    for row, solver in ((newton, "newton"), (ipopt, "ipopt")):
        plan = result.plans[row.label]
        assert plan.problem.solver.foot_solver == solver
        assert all(s.nlp.solver == solver for s in plan.steps)
    # each step's optimum agrees to 1e-9 of its score (tests/step/test_newton.py); the feet
    # differ by up to about 1e-7 m, which the next steps start from: the totals to 1e-6
    assert newton.total_cost == pytest.approx(ipopt.total_cost, rel=1e-6)
    assert newton.seconds > 0 and ipopt.seconds > 0


def test_a_row_says_what_its_planner_warned_of(short):
    """With double support greedy-ipopt refines by Newton (Ipopt knows the instant switch
    only): its row says so; greedy-nlp's has nothing to say."""
    with_ds = replace(short, gait=replace(short.gait, double_support=0.1))
    with pytest.warns(RuntimeWarning, match="refined by Newton"):
        result = compare_planners(with_ds, VARIANTS[1:3])
    newton, ipopt = result.rows
    assert newton.ok and ipopt.ok and newton.message == ""
    assert "refined by Newton" in ipopt.message and "ipopt" in ipopt.message
    assert ipopt.total_cost == newton.total_cost


@pytest.mark.slow   # every registered planner of the default set, however long they take
def test_every_registered_default_variant_plans_the_short_problem(short):
    result = compare_planners(short)
    for row in result.rows:
        if row.planner in PLANNERS:
            assert row.status in ("ok", "infeasible", "refused"), row
        else:
            assert row.status == "skipped"
    assert result.rows[0].ok and result.rows[1].ok


def test_rows_round_trip_through_json_and_tabulate(greedy_pair):
    rows = greedy_pair[0].rows
    data = json.loads(json.dumps([planner_row_to_dict(r) for r in rows], allow_nan=False))
    assert [d["label"] for d in data] == ["greedy-grid", "greedy-nlp", "ghost"]
    assert data[0]["planner"] == "greedy" and data[0]["ratio_to_best"] == rows[0].ratio
    assert data[2]["total_cost"] is None and data[2]["status"] == "skipped"
    assert tuple(planner_row_from_dict(d) for d in data) == rows
    table = planner_table(rows)
    assert "total S [1/(m s^2)]" in table and "mean speed [m/s]" in table
    assert "ghost: skipped: no planner 'no-such-planner'" in table
    assert table.splitlines()[0].split()[0] == "planner"
