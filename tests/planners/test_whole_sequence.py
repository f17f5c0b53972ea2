"""The whole-sequence planners against the paper's loop on every shipped problem: on one CoM
path, nlp <= dp <= greedy (grid search) in total cost, every plan certified."""

from __future__ import annotations

import warnings

import pytest

import planner
from planner.planners.compare import compare_planners
from planner.problems import resolve_spec, shipped_problems

QUICK = ("flat", "paper_fig5a")
NAMES = [name for name in shipped_problems() if name != "infeasible_corridor"]


def total(row) -> float:
    return row.total_cost          # + step_weight * steps: the weight is 0 in every shipped problem


@pytest.mark.parametrize("name", [pytest.param(n, marks=() if n in QUICK else pytest.mark.slow)
                                  for n in NAMES])
def test_nlp_no_worse_than_dp_no_worse_than_greedy(name):
    problem = planner.load_problem(resolve_spec(name))
    assert problem.gait.step_weight == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        rows = {r.label: r for r in compare_planners(problem).rows}
    assert {"greedy-grid", "dp", "nlp"} <= set(rows)
    for label in ("greedy-grid", "dp", "nlp"):
        assert rows[label].status == "ok" and rows[label].certified, (label, rows[label].message)
    greedy, dp, nlp = (total(rows[k]) for k in ("greedy-grid", "dp", "nlp"))
    slack = 1e-9 * max(greedy, 1.0) + 1e-12
    assert dp <= greedy + slack
    assert nlp <= dp + slack
