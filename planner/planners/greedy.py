"""The sequential footstep loop, the paper's Algorithm 1 (docs/math.md section 6).

From F0, repeatedly: the cost landscape over the step window (grid), the NLP optimum
warm-started from it, the selected foothold, recorded by the exact methods; until a foothold
reaches ``goal_x`` or no candidate is feasible.
"""

from __future__ import annotations

import time

import numpy as np

from ..results.plan import Plan
from ..results.records import GridSummary, LandscapeSummary, NlpSummary, StepRecord
from ..step.contact import step_contact
from ..step.grid import GridResult, grid_search
from ..step.refine import NlpResult, nlp_search
from .base import Planner
from .common import Context, apex_velocity, evaluate_step, first_foot, transition_state, usable


def grid_summary(g: GridResult) -> GridSummary:
    return GridSummary(g.foot, float(g.cost), g.evaluated, float(g.seconds))


def nlp_summary(n: NlpResult) -> NlpSummary:
    return NlpSummary(n.foot, float(n.cost), n.status, float(n.seconds), n.solves, n.iterations,
                      bool(n.improved), n.statuses)


class GreedyPlanner(Planner):
    """Each foothold minimises its own step's score, one step after the other."""

    name = "greedy"

    def plan(self, ctx: Context) -> Plan:
        problem, path, model = ctx.problem, ctx.path, ctx.model
        terrain, gait, solver = ctx.terrain, problem.gait, problem.solver
        exact_model = ctx.exact_model
        nlp = ctx.nlp
        back = first_foot(problem)
        t_loop = time.perf_counter()
        for i in range(1, gait.max_steps + 1):
            v1, v2 = apex_velocity(gait, i - 1), apex_velocity(gait, i)
            grid = grid_search(path, terrain, back, v1, v2, model, solver.grid_step,
                               gait.progress_weight, solver.tie_break)
            if grid.index is None:
                land = grid.landscape
                counts = land.reason_counts()
                why = "; ".join(f"{n} {r}" for r, n in counts.items())
                hints = "; ".join(land.hints()) or "widen robot.step_length or change the CoM path"
                lo, hi = back[0] + model.step_length[0], back[0] + model.step_length[1]
                ctx.timings["steps"] = time.perf_counter() - t_loop
                raise ctx.fail(f"step {i}: no feasible foothold from x={back[0]:.4f} m in "
                               f"[{lo:.4f}, {hi:.4f}] m ({grid.evaluated} candidate"
                               f"{'' if grid.evaluated == 1 else 's'}: {why}); "
                               f"{hints}", step=i, reasons=counts)
            step_warnings: list[str] = []
            chosen, nlp_res = grid.foot, None
            if nlp is not None:
                nlp_res = nlp_search(nlp, path, terrain, back, v1, v2, model, grid,
                                     gait.progress_weight)
                if nlp_res.statuses and not nlp_res.succeeded:
                    step_warnings.append(f"step {i}: Ipopt did not converge "
                                         f"({', '.join(nlp_res.statuses)}); kept the grid foothold")
                    ctx.warn(step_warnings[-1])
                chosen = nlp_res.foot
            final = evaluate_step(path, terrain, back, chosen, v1, v2, exact_model)
            if not usable(final) and nlp is not None and not np.allclose(chosen, grid.foot, 0, 1e-12):
                step_warnings.append(f"step {i}: the NLP foothold x={chosen[0]:.4f} m fails the exact "
                                     f"evaluation ({final.reasons()[0]}); kept the grid foothold")
                ctx.warn(step_warnings[-1])
                chosen = np.asarray(grid.foot, float)
                final = evaluate_step(path, terrain, back, chosen, v1, v2, exact_model)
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
                                step_contact(final, terrain))
            ctx.steps.append(record)
            if ctx.progress is not None:
                ctx.progress(i, record)
            back = record.front
            if back[0] >= gait.goal_x - 1e-12:
                ctx.timings["steps"] = time.perf_counter() - t_loop
                return ctx.plan("ok")
        ctx.timings["steps"] = time.perf_counter() - t_loop
        raise ctx.fail(f"goal x={gait.goal_x} m not reached within max_steps={gait.max_steps} "
                       f"(last foothold x={back[0]:.4f} m); raise gait.max_steps or move "
                       f"gait.goal_x back", step=gait.max_steps)
