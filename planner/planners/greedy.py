"""The sequential footstep loop, the paper's Algorithm 1 (docs/math.md section 6).

From F0, repeatedly: the cost landscape over the step window (grid), the NLP optimum
warm-started from it, the selected foothold, recorded by the exact methods; until a foothold
reaches ``goal_x`` or no candidate is feasible. With an apex velocity range each step also
chooses the front foot's velocity among the levels in reach of the back foot's
(:func:`best_level`), greedily too.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..results.plan import Plan
from ..results.records import GridSummary, LandscapeSummary, NlpSummary, StepRecord
from ..step.contact import step_contact
from ..step.grid import GridResult, grid_search
from ..step.select import score, select, tie_tolerance
from ..step.newton import newton_search
from ..step.refine import NlpResult, chosen_row, nlp_search
from .base import Planner
from .ds_limit import double_support_note
from .common import (Context, apex_velocity, double_support_state, evaluate_step, first_foot,
                     first_velocity, transition_state, usable, velocity_levels)


def grid_summary(g: GridResult) -> GridSummary:
    return GridSummary(g.foot, float(g.cost), g.evaluated, float(g.seconds))


def nlp_summary(n: NlpResult) -> NlpSummary:
    return NlpSummary(n.foot, float(n.cost), n.status, float(n.seconds), n.solves, n.iterations,
                      bool(n.improved), n.statuses, n.solver)


def best_level(ctx: Context, back, v_back: float) -> tuple[float, GridResult]:
    """With an apex velocity range: the grid search at every level within
    ``gait.max_velocity_change`` of ``v_back`` (and at ``gait.end_velocity``), and the level
    whose best candidate scores lowest (ties: the longer step, then the smaller change).

    A candidate at or past ``goal_x`` ends the plan, so with ``gait.end_velocity`` it counts
    only at that velocity; a candidate short of it only at a velocity from which the end velocity
    is still in reach (within ``max_velocity_change`` per step over the fewest steps left)."""
    problem = ctx.problem
    gait, solver = problem.gait, problem.solver
    levels = list(velocity_levels(gait, solver.velocity_levels)) + [float(v_back)]
    if gait.end_velocity is not None:
        levels.append(float(gait.end_velocity))
    dv = math.inf if gait.max_velocity_change is None else gait.max_velocity_change
    levels = sorted({v for v in levels if abs(v - v_back) <= dv + 1e-12},
                    key=lambda v: (abs(v - v_back), v))
    def search(v: float) -> GridResult:
        grid = grid_search(ctx.path, ctx.terrain, back, v_back, v, ctx.model, solver.grid_step,
                           gait.progress_weight, solver.tie_break)
        if gait.end_velocity is None:
            return grid
        land = grid.landscape
        x = land.feet[:, 0]
        left = np.ceil(np.maximum(gait.goal_x - 1e-12 - x, 0.0) / problem.robot.step_length[1])
        reaches = x >= gait.goal_x - 1e-12
        unreachable = abs(v - gait.end_velocity) > dv * left + 1e-12
        cost = np.where(unreachable | (reaches & (v != gait.end_velocity)), np.nan, land.cost)
        index = select(cost, x - back[0], gait.progress_weight, solver.tie_break)
        return GridResult(land, index, grid.seconds)

    # Each level's best (velocity, score, foot x). Only the lowest-scoring level's landscape is
    # kept (one per level can be large); a tie broken towards another level evaluates that
    # level's again.
    found, kept = [], None
    for v in levels:
        grid = search(v)
        if grid.index is not None:
            sc = score(grid.cost, grid.foot[0] - back[0], gait.progress_weight)
            found.append((v, sc, float(grid.foot[0])))
            if kept is None or sc < kept[1]:
                kept = (v, sc, grid)
    if not found:
        return levels[0], search(levels[0])
    scores = np.array([f[1] for f in found])
    ties = np.flatnonzero(scores <= scores.min() + tie_tolerance(scores))
    steps = np.array([found[k][2] for k in ties])
    pick = ties[int(np.argmax(steps)) if solver.tie_break == "progress" else int(np.argmin(steps))]
    v = found[pick][0]
    return v, kept[2] if v == kept[0] else search(v)


#: The phase the progress is told of (:func:`planner.planners.common.notify`).
STEPS_PHASE = "steps"


class GreedyPlanner(Planner):
    """Each foothold minimises its own step's score, one step after the other."""

    name = "greedy"

    def plan(self, ctx: Context) -> Plan:
        problem, path, model = ctx.problem, ctx.path, ctx.model
        terrain, gait, solver = ctx.terrain, problem.gait, problem.solver
        exact_model = ctx.exact_model
        nlp, foot_solver = ctx.nlp, ctx.foot_solver
        # The search's own evaluation of the chosen foot is the record's first when the search
        # used the record's methods.
        reuse = (model.phase, model.transition) == (exact_model.phase, exact_model.transition)
        back = first_foot(problem)
        t_loop = time.perf_counter()
        v1 = first_velocity(gait)
        ctx.notify(STEPS_PHASE, "start")
        for i in range(1, gait.max_steps + 1):
            if gait.velocity_range is None:
                v2 = apex_velocity(gait, i)
                grid = grid_search(path, terrain, back, v1, v2, model, solver.grid_step,
                                   gait.progress_weight, solver.tie_break)
            else:
                v2, grid = best_level(ctx, back, v1)
            if grid.index is None:
                land = grid.landscape
                counts = land.reason_counts()
                why = "; ".join(f"{n} {r}" for r, n in counts.items())
                hints = "; ".join(land.hints()) or "widen robot.step_length or change the CoM path"
                lo, hi = back[0] + model.step_length[0], back[0] + model.step_length[1]
                ctx.timings["steps"] = time.perf_counter() - t_loop
                note = double_support_note(ctx, back, v1, v2, counts)
                raise ctx.fail(f"step {i}: no feasible foothold from x={back[0]:.4f} m in "
                               f"[{lo:.4f}, {hi:.4f}] m ({grid.evaluated} candidate"
                               f"{'' if grid.evaluated == 1 else 's'}: {why}){note}; "
                               f"{hints}", step=i, reasons=counts)
            step_warnings: list[str] = []
            chosen, nlp_res, first = grid.foot, None, None
            if foot_solver is not None:
                if foot_solver == "ipopt":
                    nlp_res = nlp_search(nlp, path, terrain, back, v1, v2, model, grid,
                                         gait.progress_weight)
                else:
                    nlp_res = newton_search(path, terrain, back, v1, v2, model, grid,
                                            gait.progress_weight)
                # (Newton keeps its best point evaluated, whatever its status)
                if nlp_res.statuses and not nlp_res.succeeded and foot_solver == "ipopt":
                    step_warnings.append(f"step {i}: Ipopt did not converge "
                                         f"({', '.join(nlp_res.statuses)}); kept the grid foothold")
                    ctx.warn(step_warnings[-1])
                chosen = nlp_res.foot
                first = nlp_res.chosen_landscape(terrain, grid) if reuse else None
            elif reuse:
                first = chosen_row(terrain, grid, None)
            final = evaluate_step(path, terrain, back, chosen, v1, v2, exact_model, first)
            if not usable(final) and foot_solver is not None and \
                    not np.allclose(chosen, grid.foot, 0, 1e-12):
                step_warnings.append(f"step {i}: the refined foothold x={chosen[0]:.4f} m fails the exact "
                                     f"evaluation ({final.reasons()[0]}); kept the grid foothold")
                ctx.warn(step_warnings[-1])
                chosen = np.asarray(grid.foot, float)
                final = evaluate_step(path, terrain, back, chosen, v1, v2, exact_model,
                                      chosen_row(terrain, grid, None) if reuse else None)
            if not usable(final):
                why = "non-finite cost or state" if final.feasible[0] else final.reasons()[0]
                if (model.phase, model.transition) == ("exact", "root"):
                    fix = "use a finer solver.grid_step, or relax the limit named"
                else:
                    fix = ("use solver.phase: exact and solver.transition: root, or raise "
                           "solver.perturbation_steps")
                ctx.timings["steps"] = time.perf_counter() - t_loop
                raise ctx.fail(f"step {i}: the foothold x={chosen[0]:.4f} m chosen with "
                               f"phase={model.phase}, transition={model.transition} is infeasible "
                               f"under the exact dynamics ({why}); {fix}", step=i,
                               reasons={why: 1})
            record = StepRecord(i, back.copy(), np.asarray(chosen, float).copy(),
                                float(final.cost[0]), transition_state(final), v1, v2,
                                grid_summary(grid), nlp_summary(nlp_res) if nlp_res else None,
                                LandscapeSummary.of(grid.landscape), tuple(step_warnings),
                                step_contact(final, terrain), double_support_state(final))
            ctx.steps.append(record)
            if ctx.progress is not None:
                ctx.progress(i, record)
            back, v1 = record.front, v2
            x0 = ctx.steps[0].back[0]
            ctx.notify(STEPS_PHASE, "advance", min(1.0, (back[0] - x0) / max(gait.goal_x - x0,
                                                                             1e-12)))
            if back[0] >= gait.goal_x - 1e-12:
                ctx.timings["steps"] = time.perf_counter() - t_loop
                ctx.notify(STEPS_PHASE, "end")
                return ctx.plan("ok")
        ctx.timings["steps"] = time.perf_counter() - t_loop
        raise ctx.fail(f"goal x={gait.goal_x} m not reached within max_steps={gait.max_steps} "
                       f"(last foothold x={back[0]:.4f} m); raise gait.max_steps or move "
                       f"gait.goal_x back", step=gait.max_steps)
