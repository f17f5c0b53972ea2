"""The paper's grid search against the NLP optimum, step by step (``planner compare``)."""

from __future__ import annotations

from ..step.grid import candidate_feet
from ..step.landscape import cost_landscape
from ..step.select import select
from ..results.records import CompareRow
from ..step.costs import StrainEnergy
from .common import search_terrain, step_model

MATCH_TOL = 1e-6     # cost difference the grid must reach to "match" the NLP
MAX_HALVINGS = 8     # finest grid tried: grid_step / 2**8


def matching_spacing(plan, step, model, tol: float = MATCH_TOL, halvings: int = MAX_HALVINGS):
    """The coarsest grid spacing (grid_step / 2^k) whose best cost is within ``tol`` of the
    NLP's at this step, measured by running the grid; (spacing, matched)."""
    problem = plan.problem
    terrain, gait = search_terrain(problem, plan.path), problem.gait
    target = step.nlp.cost
    spacing = problem.solver.grid_step
    for _ in range(halvings + 1):
        feet, slopes = candidate_feet(terrain, step.back[0], model.step_length, spacing)
        land = cost_landscape(plan.path, step.back, feet, step.v_back, step.v_front, model,
                              back_slope=float(terrain.slope(step.back[0])), front_slopes=slopes)
        k = select(land.cost, feet[:, 0] - step.back[0], gait.progress_weight,
                   problem.solver.tie_break)
        if k is not None and land.cost[k] <= target + tol:
            return spacing, True
        spacing /= 2
    return spacing * 2, False


def compare_plan(plan, measure_spacing: bool = True, progress=None) -> list[CompareRow]:
    """Per step that ran the NLP: grid foot/cost/time, NLP foot/cost/time/status, improvement,
    and (``measure_spacing``) the grid spacing that matches the NLP.

    The landscapes are the plan's own: its cost and added limits (``Plan.cost``,
    ``Plan.limits``). A reloaded plan made with another cost than the strain energy has lost
    its cost object: give it back with ``dataclasses.replace(plan, cost=...)``.
    """
    if plan.cost is None and plan.cost_name != StrainEnergy.name:
        raise ValueError(f"the plan was made with the cost {plan.cost_name!r}, which a reloaded "
                         "plan does not carry; set Plan.cost to it")
    model = step_model(plan.problem, plan.cost, plan.limits)
    rows = []
    for step in plan.steps:
        g, n = step.grid, step.nlp
        if g is None or n is None:
            continue
        spacing, matched = (matching_spacing(plan, step, model) if measure_spacing
                            else (None, False))
        row = CompareRow(step.index, float(g.to[0]), g.cost, g.seconds, float(n.to[0]), n.cost,
                         n.seconds, n.status, g.cost - n.cost, spacing, matched)
        rows.append(row)
        if progress is not None:
            progress(step.index, row)
    return rows
