"""Footstep planners over a planned CoM path, and :func:`solve`, the one entry point.

``greedy`` is the paper's sequential loop (Algorithm 1); whole-sequence planners register beside
it (:func:`~planner.planners.base.register_planner`): ``base`` (the registry, the planner's
context), ``greedy``, ``dp`` (dynamic programming over candidate footholds), ``sequence`` (dp
refined over the whole sequence), ``chain`` (its default refinement: Newton on dp's chain of
footholds), ``compare`` (the planners side by side), ``common`` (what they share),
``ds_limit`` (the largest double support a failing step fits), ``velocities`` (dp's apex
velocity levels), ``replan`` (a new plan from a measured CoM state, :func:`planner.replan`),
``replan_state`` (the apex of a measured state, the stance feet's probe curves a plan's replans
reuse), ``replan_records`` (a replan's new steps recorded together), ``replan_recovery``
(recovery steps: the swing floor cut to bring a pushed state's speed back), ``replan_bench`` (the
replan time for ``planner bench``) and
``relative`` (a problem far from the origin planned relative to its start) and ``budget`` (the
work and memory a spec asks for, and :func:`~planner.planners.budget.load_problem` holding a
spec to them).

It may import the certificate, the results, the steps and every room below them (numpy; CasADi
through the steps' NLPs); never the figures, the sweeps or the command line.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING

from ..errors import InfeasibleError, SpecError
from ..geometry.path import ComPath
from ..geometry.terrain import Terrain
from ..model.limits import Limit
from ..results.plan import Plan
from ..step.costs import NoSymbolicForm, StepCost, StrainEnergy
from .base import PLANNERS, Planner, UnknownPlannerError, get_planner, register_planner
from .common import Context, ProgressFn, build_foothold_nlp, notify, plan_path, step_model
from .dp import DpPlanner, plan_dp
from .greedy import GreedyPlanner
from .relative import moved_error, moved_plan, moved_problem, moved_progress, offset
from .sequence import SequencePlanner

if TYPE_CHECKING:     # casadi loads only with the Ipopt refinement
    from ..step.foot_nlp import FootholdNLP

register_planner(GreedyPlanner)
register_planner(DpPlanner)
register_planner(SequencePlanner)

__all__ = ["solve", "Planner", "PLANNERS", "register_planner", "get_planner",
           "UnknownPlannerError", "GreedyPlanner", "DpPlanner", "plan_dp", "SequencePlanner",
           "Context"]


def warn_about_footholds(ctx: Context) -> None:
    """Warnings on the foothold rules a problem cannot apply: F0 in a keep-out zone (the plan
    starts there as given), a terrain class of the user's (no margins nor steep-piece zones)."""
    problem = ctx.problem
    robot, x0 = problem.robot, problem.gait.first_foot
    if not isinstance(problem.terrain, Terrain):
        if robot.foot_margin > 0 or robot.friction is not None:
            ctx.warn("the terrain is a TerrainModel of its own: it keeps its own foothold "
                     "rules, robot.foot_margin and the steep-piece keep-out zones do not apply")
    elif not bool(ctx.terrain.allowed(x0)):
        ctx.warn(f"gait.first_foot (x={x0:g} m) lies in a keep-out zone (within "
                 f"robot.foot_margin = {robot.foot_margin:g} m of a no-step zone or of terrain "
                 "steeper than the friction cone, or within robot.foot_radius of a vertex where "
                 "the terrain turns by more than 10 degrees): the plan starts there as given")


def solve(problem, progress: ProgressFn | None = None, path_plan=None,
          nlp: FootholdNLP | None = None, *, cost: StepCost | None = None,
          limits: tuple[Limit, ...] | list[Limit] = (), planner: str | None = None) -> Plan:
    """Plan the CoM path and the footholds of ``problem``.

    Parameters
    ----------
    problem
        A :class:`planner.Problem` (see :func:`planner.load_problem`).
    progress
        Called as ``progress(step_index, step)`` after every step.
    path_plan
        Reuse an already planned CoM path: a :class:`~planner.compath.planning.PathPlan`, or a
        :class:`~planner.geometry.path.ComPath` of your own (sweeps, replanning, tests).
    nlp
        Reuse a built foothold NLP of the same structure (same window, cost and limit kinds);
        the footholds are then refined by Ipopt whatever ``solver.foot_solver`` says.
    cost
        The step cost to minimise (:class:`~planner.step.costs.StepCost`); the strain energy S
        by default. Without a symbolic form the footholds are chosen on the grid.
    limits
        Limits added to the problem's (:class:`~planner.model.limits.Limit`).
    planner
        The registered planner to use (``greedy``: the paper's Algorithm 1; ``dp``, ``nlp``:
        the whole sequence); default ``problem.solver.planner``.

    Notes
    -----
    A problem whose start lies farther than :data:`~planner.planners.relative.FAR` from the
    origin is planned relative to its start, and the plan moved back
    (:mod:`planner.planners.relative`): a translation changes neither its footholds relative
    to the start nor its cost beyond rounding.

    The searches use the problem's methods (``solver.phase``, ``solver.transition``); the
    chosen foothold is then evaluated once more with the exact methods, and that evaluation is
    what the plan records (the step's ``cost`` and ``transition``), so the plan passes its
    certificate whichever method searched. The method's own costs stay in ``grid`` / ``nlp``.

    Raises
    ------
    InfeasibleError
        The CoM path cannot fit, or a step has no feasible candidate; ``.partial`` holds the
        plan so far (status "infeasible").
    """
    started = time.perf_counter()
    name = problem.solver.planner if planner is None else planner
    try:
        chosen = get_planner(name)
    except UnknownPlannerError as exc:
        if planner is not None:
            raise
        raise SpecError(str(exc), source=problem.source, field="solver.planner") from exc
    if name != problem.solver.planner:      # the plan's spec says which planner made it
        problem = replace(problem, solver=replace(problem.solver, planner=name))
    far = (offset(problem) if path_plan is None and nlp is None and not limits
           and (cost is None or type(cost) is StrainEnergy) else None)
    if far is not None:                     # planned relative to its start (planners.relative)
        dx, dz = far
        try:
            plan = solve(moved_problem(problem, dx, dz), moved_progress(progress, dx, dz),
                         cost=cost, planner=name)
        except InfeasibleError as exc:
            raise moved_error(exc, problem, dx, dz) from exc
        return moved_plan(plan, problem, dx, dz)
    if path_plan is None:
        notify(progress, "CoM path", "start")
        path_plan = plan_path(problem, started)
        notify(progress, "CoM path", "end")
    path, plan_of_path = ((path_plan, None) if isinstance(path_plan, ComPath)
                          else (path_plan.path, path_plan))
    ctx = Context(problem, name, path, plan_of_path, step_model(problem, cost, tuple(limits)),
                  None, progress, started)
    ctx.timings["path"] = time.perf_counter() - started
    warn_about_footholds(ctx)
    if (problem.robot.step_length[0] == 0 and problem.gait.progress_weight == 0
            and isinstance(ctx.model.cost, StrainEnergy)):
        ctx.warn("robot.step_length has a minimum of 0 and gait.progress_weight is 0: S tends "
                 "to 0 with the step, so the minimum-energy rule takes very short steps; give a "
                 "positive minimum or a progress weight")
    if problem.solver.foot_search == "nlp" and chosen.uses_foothold_nlp \
            and ctx.model.double_support > 0:
        # the numpy refinement evaluates the exact landscape, the double support solved inside
        # every evaluation; the Ipopt NLP knows the instant switch only
        if problem.solver.foot_solver == "ipopt" or nlp is not None:
            ctx.warn("gait.double_support > 0: the footholds are refined by Newton "
                     "(solver.foot_solver: ipopt knows the instant switch only)")
        ctx.foot_solver = "newton"
    elif problem.solver.foot_search == "nlp" and chosen.uses_foothold_nlp and nlp is None \
            and problem.solver.foot_solver == "newton":
        ctx.foot_solver = "newton"      # the numpy refinement: nothing to build
    elif problem.solver.foot_search == "nlp" and chosen.uses_foothold_nlp:
        if nlp is None:
            t0 = time.perf_counter()
            try:
                nlp = build_foothold_nlp(problem, path, ctx.model)
            except NoSymbolicForm as exc:
                ctx.warn(str(exc))
            ctx.timings["nlp_build"] = time.perf_counter() - t0
        elif type(nlp.cost_model) is not type(ctx.model.cost):
            raise ValueError(f"the foothold NLP given was built for the cost "
                             f"{type(nlp.cost_model).__name__}, not "
                             f"{type(ctx.model.cost).__name__}; build one for this cost")
        ctx.nlp = nlp
        ctx.foot_solver = None if nlp is None else "ipopt"
    return chosen.plan(ctx)
