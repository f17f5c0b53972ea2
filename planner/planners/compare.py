"""``planner compare``: the planners side by side on one CoM path, and the paper's question,
the grid search against the NLP optimum, step by step.

:func:`compare_planners` plans the CoM path once and hands it to every planner variant
(:data:`VARIANTS`: greedy with the grid search, greedy with the Newton refinement and with
Ipopt's, ``dp``, ``nlp``),
one typed :class:`~planner.results.records.PlannerRow` each; a variant whose planner is not
registered is skipped, one that fails is a row with its message. :func:`compare_plan` compares
the grid's and the NLP's choice at every step of one plan.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

from ..errors import InfeasibleError, SpecError
from ..geometry.path import ComPath
from ..results.plan import Plan
from ..results.records import CompareRow, PlannerRow
from ..results.uncertified import certified_or_infeasible
from ..step.costs import StrainEnergy
from ..step.grid import candidate_feet
from ..step.landscape import cost_landscape
from ..step.select import TIE_RTOL, TIE_TOL, select
from . import solve
from .base import PLANNERS
from .common import ProgressFn, plan_path, search_terrain, step_model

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


# -- the planners side by side ---------------------------------------------------------------------

@dataclass(frozen=True)
class Variant:
    """One column of the comparison: a registered planner with a foothold search.

    ``foot_search`` and ``foot_solver`` None keep the spec's ``solver.foot_search`` and
    ``solver.foot_solver``; every other option is the spec's.
    """

    label: str
    planner: str
    foot_search: str | None = None
    foot_solver: str | None = None


#: The variants ``planner compare`` runs, in its table's order: the paper's sequential loop with
#: each foothold search (the grid; refined by Newton steps; refined by Ipopt, the reference),
#: then the whole-sequence planners (each with the spec's options).
VARIANTS = (Variant("greedy-grid", "greedy", "grid"),
            Variant("greedy-nlp", "greedy", "nlp", "newton"),
            Variant("greedy-ipopt", "greedy", "nlp", "ipopt"),
            Variant("dp", "dp"),
            Variant("nlp", "nlp"))


@dataclass(frozen=True)
class PlannerComparison:
    """What :func:`compare_planners` found: a row per variant, in order, and each variant's plan
    (the partial plan when infeasible; None when skipped or refused)."""

    rows: tuple[PlannerRow, ...]
    plans: dict[str, Plan | None] = field(default_factory=dict)
    path: ComPath | None = None       # the shared CoM path
    path_seconds: float = 0.0         # [s] planning it (0 when given)
    errors: dict[str, BaseException] = field(default_factory=dict)   # label -> internal error

    @property
    def best(self) -> PlannerRow | None:
        """The ok row of the lowest total cost (the first of equals), None without one."""
        ok = [r for r in self.rows if r.ok]
        return min(ok, key=lambda r: r.total_cost) if ok else None


def plan_measures(plan: Plan) -> dict:
    """Steps, total cost, distance [m], duration [s], mean forward speed [m/s], footholds and
    step costs of a plan (complete or partial)."""
    steps = plan.steps
    feet = plan.footholds
    distance = float(feet[-1][0] - feet[0][0]) if steps else 0.0
    duration = float(sum(s.transition.t_back + s.transition.t_front for s in steps))
    speed = distance / duration if duration > 0 and math.isfinite(duration) else None
    return dict(steps=len(steps), total_cost=plan.total_cost, distance=distance,
                duration=duration, mean_speed=speed,
                footholds=tuple((float(x), float(z)) for x, z in feet),
                step_costs=tuple(float(s.cost) for s in steps))


def _ratio(cost: float | None, best: float | None) -> float | None:
    """cost / best; exactly 1 when the two tie as the foothold selection's scores do (within
    ``TIE_TOL + TIE_RTOL * |best|``: below the method's accuracy, so that a flat path's S of
    about 1e-29 is a tie, not a ratio of rounding errors); None when best is 0 to that accuracy
    (or negative) and cost is not: the ratio means nothing then."""
    if cost is None or best is None:
        return None
    if abs(cost - best) <= TIE_TOL + TIE_RTOL * abs(best):
        return 1.0
    if best > TIE_TOL:
        return cost / best
    return None


def planner_row(variant: Variant, foot_search: str, plan: Plan | None, status: str,
                message: str = "", seconds: float = 0.0) -> PlannerRow:
    """The row of one variant; the totals only for an ok plan, the counts and footholds for a
    partial one too, the certificate of an ok plan checked here."""
    row = PlannerRow(variant.label, variant.planner, foot_search, status, seconds=seconds,
                     message=message)
    if plan is None:
        return row
    measured = plan_measures(plan)
    if status != "ok":
        return replace(row, steps=measured["steps"], footholds=measured["footholds"],
                       step_costs=measured["step_costs"])
    checked = plan if plan.verification is not None else plan.verify()
    certified = bool(checked.verification.get("ok", False))
    if not certified and plan.fallback is not None:
        # (the nlp planner's plan failing its certificate gives way to dp's, as in solve)
        kept = certified_or_infeasible(checked)
        if kept.ok:
            said = "; ".join(w for w in (message, kept.warnings[-1]) if w)
            return replace(row, **plan_measures(kept), certified=True, message=said)
    return replace(row, **measured, certified=certified)


def with_ratios(rows) -> tuple[PlannerRow, ...]:
    """The rows with ``ratio``: each ok row's total cost over the lowest."""
    ok = [r.total_cost for r in rows if r.ok]
    best = min(ok) if ok else None
    return tuple(replace(r, ratio=_ratio(r.total_cost, best)) if r.ok else r for r in rows)


def compare_planners(problem, variants=VARIANTS, *, path_plan=None,
                     progress: Callable[[PlannerRow], None] | None = None,
                     step_progress: ProgressFn | None = None,
                     keep_errors: bool = False) -> PlannerComparison:
    """Plan ``problem`` with every variant over one CoM path, planned once here (or
    ``path_plan``, as :func:`planner.solve` takes it) and reused by each.

    ``progress(row)`` is called after each variant; ``step_progress(i, step)`` after each step
    (as :func:`planner.solve`'s ``progress``). A variant whose planner is not in
    :data:`planner.planners.PLANNERS` is a ``"skipped"`` row, one that is infeasible an
    ``"infeasible"`` row with its message (and its partial plan's steps), one whose planner
    refuses the spec (:class:`~planner.errors.SpecError`) a ``"refused"`` row. ``seconds`` is
    each variant's wall time on the shared path, its foothold NLP's build included. With
    ``keep_errors``, any other exception of a planner (a bug) is an ``"error"`` row too, the
    exception kept in ``errors``, so that the other planners' results are not lost; without,
    it propagates.

    Raises
    ------
    InfeasibleError
        No CoM path fits (``.partial`` as :func:`planner.solve`'s); no planner ran.
    """
    started = time.perf_counter()
    if path_plan is None:
        path_plan = plan_path(problem, started)
    path_seconds = time.perf_counter() - started
    path = path_plan if isinstance(path_plan, ComPath) else path_plan.path
    rows, plans, errors = [], {}, {}
    for variant in variants:
        foot_search = variant.foot_search or problem.solver.foot_search
        plan = None
        if variant.planner not in PLANNERS:
            row = planner_row(variant, foot_search, None, "skipped",
                              f"no planner {variant.planner!r} is registered (registered: "
                              f"{', '.join(sorted(PLANNERS))})")
        else:
            solver = replace(problem.solver, planner=variant.planner, foot_search=foot_search,
                             foot_solver=variant.foot_solver or problem.solver.foot_solver)
            t0 = time.perf_counter()
            try:
                plan = solve(replace(problem, solver=solver), progress=step_progress,
                             path_plan=path_plan)
                # (what the planner warned of: a foothold solver replaced, say)
                status, message = "ok", "; ".join(plan.warnings)
            except InfeasibleError as exc:
                plan, status, message = exc.partial, "infeasible", str(exc)
            except SpecError as exc:
                status, message = "refused", str(exc)
            except Exception as exc:   # noqa: BLE001 - a planner's bug, kept as its row
                if not keep_errors:
                    raise
                errors[variant.label] = exc
                status, message = "error", f"internal error: {type(exc).__name__}: {exc}"
            seconds = time.perf_counter() - t0
            row = planner_row(variant, foot_search, plan, status, message, seconds)
        rows.append(row)
        plans[variant.label] = plan
        if progress is not None:
            progress(row)
    return PlannerComparison(with_ratios(rows), plans, path, path_seconds, errors)
