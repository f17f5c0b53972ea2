"""Add a footstep planner beside the paper's greedy loop.

    python examples/custom_planner.py

A planner is a :class:`planner.Planner` with a ``name`` and a ``plan(ctx)`` method; registered
with :func:`planner.register_planner`, it is chosen with ``planner.solve(problem, planner=NAME)``.
The context ``ctx`` holds the problem, its CoM path and step model (cost and limits), the
foothold NLP when one is built, and the plan so far: append a
:class:`~planner.results.records.StepRecord` per step and finish with ``ctx.plan("ok")``, or
``raise ctx.fail(message)`` to end with the partial plan kept.

The planner here takes, at every step, the farthest feasible foothold of the window: a
baseline that trades the cost away for progress.
"""

from __future__ import annotations

import numpy as np

import planner
from planner.problems import shipped_problem
from planner.planners.common import (apex_velocity, double_support_state, evaluate_step,
                                     first_foot, transition_state, usable)
from planner.results.records import GridSummary, LandscapeSummary, StepRecord
from planner.step.grid import grid_search


@planner.register_planner
class FarthestStepPlanner(planner.Planner):
    """Each step lands on the farthest feasible candidate of the step window."""

    name = "farthest"
    uses_foothold_nlp = False

    def plan(self, ctx):
        problem, path, model = ctx.problem, ctx.path, ctx.model
        terrain, gait = ctx.terrain, problem.gait      # the terrain less its keep-out zones
        back = first_foot(problem)
        for i in range(1, gait.max_steps + 1):
            v1, v2 = apex_velocity(gait, i - 1), apex_velocity(gait, i)
            grid = grid_search(path, terrain, back, v1, v2, model, problem.solver.grid_step)
            land = grid.landscape
            feasible = np.flatnonzero(land.feasible)
            if feasible.size == 0:
                raise ctx.fail(f"step {i}: no feasible foothold from x={back[0]:.4f} m", step=i,
                               reasons=land.reason_counts())
            k = int(feasible[np.argmax(land.feet[feasible, 0])])
            record = evaluate_step(path, terrain, back, land.feet[k], v1, v2, ctx.exact_model)
            if not usable(record):
                raise ctx.fail(f"step {i}: the foothold fails the exact evaluation", step=i)
            step = StepRecord(i, back, land.feet[k], float(record.cost[0]),
                              transition_state(record), v1, v2,
                              GridSummary(land.feet[k], float(land.cost[k]), len(land.feet),
                                          grid.seconds),
                              landscape=LandscapeSummary.of(land),
                              double_support=double_support_state(record))  # None at T = 0
            ctx.steps.append(step)
            back = step.front
            if back[0] >= gait.goal_x - 1e-12:
                return ctx.plan("ok")
        raise ctx.fail(f"goal x={gait.goal_x} m not reached in {gait.max_steps} steps")


def main(name: str = "step_up") -> dict[str, planner.Plan]:
    problem = planner.load_problem(shipped_problem(name))
    plans = {which: planner.solve(problem, planner=which).verify() for which in ("greedy", "farthest")}
    for which, plan in plans.items():
        print(f"{which:>9}: {len(plan.steps):2d} steps, total cost {plan.total_cost:.4g}, "
              f"certificate {'ok' if plan.verification['ok'] else 'FAILED'}")
    return plans


if __name__ == "__main__":
    main()
