"""Replanning from the state the robot is in: :func:`replan` (docs/replanning.md).

A plan is a fixed sequence of footholds for one initial state. From a measured CoM state (x, xd)
over the stance foothold ``plan.footholds[stance]`` (z and zd are held on the CoM path by the
controller, so the path is kept), :func:`replan` returns a new plan that starts on that foothold
with the apex velocity of the phase curve through the state
(:func:`~planner.planners.replan_state.apex_velocity_through`), and steers the apex velocity
back to the old plan's within ``gait.max_velocity_change`` per step.

Two ways to choose the footholds after the stance (``horizon``):

``horizon`` = N (an int >= 1; the default :data:`DEFAULT_HORIZON`)
    At most N new footholds, each the grid optimum of its step at the scheduled apex velocity
    (refined by the plan's Newton search only with :data:`REFINE_NEW_FOOTHOLDS`); at every step
    the old plan's footholds in reach whose apex velocity is within ``max_velocity_change`` of
    the current one are tried first, and the feasible one of least total cost (the step's and
    the old plan's remaining steps') re-joins the old plan:
    its remaining steps are kept as they are. Not re-joined after N steps: as ``math.inf``.
``horizon`` = ``math.inf``
    The apex velocity is steered back by new footholds as above, and the rest is planned again
    to the goal with the plan's own planner (``plan.planner``), cost and limits.

The Replanner of a plan (its path, search terrain, step models and the old steps' remaining
costs) is built on the first replan and kept while the plan lives (:func:`replanner_of`).
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InfeasibleError, SpecError
from ..results.plan import Plan
from ..results.records import LandscapeSummary, StepRecord
from ..step.contact import step_contact
from ..step.costs import StrainEnergy
from ..step.landscape import cost_landscape
from ..step.grid import GridResult, candidate_feet
from ..step.newton import newton_search
from ..step.refine import chosen_row
from ..step.select import select
from . import solve
from .common import double_support_state, evaluate_step, search_terrain, step_model, \
    transition_state
from .greedy import grid_summary, nlp_summary
from .replan_records import Pending, records, switch_x, usable_after
from .replan_recovery import (STEERED_TOL, kept_note, recovery_note, recovery_plan, speed_left,
                              with_warning)
from .replan_state import StanceProbe, apex_velocity_through, velocity_schedule_step

#: New footholds at most before the replanned steps must re-join the old plan (docs/replanning.md:
#: states pushed by -20 % to +20 % at 1 m/s re-join within two).
DEFAULT_HORIZON = 4
#: Fractions of the scheduled velocity change (towards the target, capped by
#: ``gait.max_velocity_change``) a free step tries, in order, when no foothold is feasible at the
#: full change (the last keeps the velocity).
CHANGE_FRACTIONS = (1.0, 0.5, 0.25, 0.0)
#: Grid points over the step window of a new foothold's search at least as coarse as this
#: (the plan's own ``solver.grid_step`` when that is coarser).
REPLAN_CANDIDATES = 32
#: Whether new footholds are refined by the Newton search when the plan's were
#: (``solver.foot_search: nlp``); measured in docs/replanning.md.
REFINE_NEW_FOOTHOLDS = False
#: Step windows' grid candidates a Replanner keeps (by the back foot's x).
KEEP_WINDOWS = 64
#: How a replan's landscapes solve their double supports (``StepModel.double_support_solver``;
#: measured in docs/replanning.md).
DOUBLE_SUPPORT_SOLVER = "newton"


@dataclass(eq=False)
class Replanner:
    """What every replan of one plan shares: its problem, CoM path, search terrain and step
    models, and the old plan's footholds, apex velocities and remaining costs."""

    plan: Plan
    problem: object
    model: object           # the plan's StepModel (its search methods, cost and limits)
    exact_model: object     # the record's: exact phase, root transition
    terrain: object         # the search terrain (keep-out zones)
    footholds: np.ndarray   # (n + 1, 2) the old plan's [m]
    velocities: np.ndarray  # (n + 1,) its apex velocities [m/s]
    tail_cost: np.ndarray   # (n + 1,) sum of the old step costs from foothold j on
    old_slopes: np.ndarray  # (n + 1,) the terrain's slope at the old footholds [-]
    old_allowed: np.ndarray  # (n + 1,) bool: the old footholds outside no-step zones
    #: the grid candidates (feet, slopes) of a back foot's step window, by its x [m]
    #: (:data:`KEEP_WINDOWS` at most): a stance replanned again searches the same window
    windows: dict = field(default_factory=dict, repr=False)
    #: the stance feet's probe curves (:class:`~planner.planners.replan_state.StanceProbe`),
    #: by foothold index (every one with a step after it): the apex of a measured state
    #: without a propagation
    probes: dict = field(default_factory=dict, repr=False)

    @classmethod
    def build(cls, plan: Plan) -> "Replanner":
        problem = plan.problem
        cost = plan.cost
        if cost is None and plan.cost_name != StrainEnergy.name:
            raise SpecError(f"the plan was planned with the cost {plan.cost_name!r}, which a "
                            "reloaded plan does not carry; replan the plan object that "
                            "planner.solve returned", field="cost")
        # (a replan's landscapes hold a few candidates: the fused Newton's double supports)
        model = replace(step_model(problem, cost, tuple(plan.limits)),
                        double_support_solver=DOUBLE_SUPPORT_SOLVER)
        costs = np.array([s.cost for s in plan.steps], float)
        tail = np.append(np.cumsum(costs[::-1])[::-1], 0.0)
        velocities = np.array([plan.apex_velocity] + [s.v_front for s in plan.steps], float)
        terrain = search_terrain(problem, plan.path)
        xs = plan.footholds[:, 0]
        return cls(plan, problem, model, replace(model, phase="exact", transition="root"),
                   terrain, plan.footholds, velocities, tail,
                   np.asarray(terrain.slope(xs), float).reshape(-1),
                   np.asarray(terrain.allowed(xs), bool).reshape(-1))

    def window(self, back_x: float) -> tuple[np.ndarray, np.ndarray]:
        """The grid candidates (feet, slopes) of the step window from ``back_x`` [m]
        (:func:`~planner.step.grid.candidate_feet` at :meth:`spacing`; kept, read-only)."""
        found = self.windows.get(back_x)
        if found is None:
            found = candidate_feet(self.terrain, back_x, self.model.step_length, self.spacing())
            for a in found:
                a.flags.writeable = False
            if len(self.windows) >= KEEP_WINDOWS:
                self.windows.pop(next(iter(self.windows)))
            found = self.windows[back_x] = found
        return found

    def probe(self, stance: int) -> StanceProbe:
        """The probe curves of foothold ``stance``, a step length each side (those of every
        foothold made together on first use, in one propagation, and kept)."""
        if not self.probes:
            lo, hi = self.plan.path.x_range
            xs = self.footholds[:-1, 0]
            reach = self.model.step_length[1]
            self.probes.update(enumerate(StanceProbe.build_all(
                self.plan.path, self.footholds[:-1], np.maximum(lo, xs - reach),
                np.minimum(hi, xs + reach))))
        return self.probes[stance]

    # -- one step ----------------------------------------------------------------------------
    def spacing(self) -> float:
        """The grid spacing [m] of a new foothold's search: the plan's ``solver.grid_step``, or
        coarser, :data:`REPLAN_CANDIDATES` points over the step window (terrain vertices are
        candidates whatever the spacing)."""
        lo, hi = self.model.step_length
        return max(self.problem.solver.grid_step, (hi - lo) / REPLAN_CANDIDATES)

    def joinable(self, back, v1: float, first_old: int) -> list[int]:
        """The old footholds (index >= ``first_old``) in reach of ``back`` whose apex velocity is
        within ``max_velocity_change`` of ``v1``, nearest first."""
        gait = self.problem.gait
        lo, hi = self.model.step_length
        dv = math.inf if gait.max_velocity_change is None else gait.max_velocity_change
        dx = self.footholds[:, 0] - back[0]
        return [j for j in range(max(first_old, 1), len(self.footholds))
                if lo - 1e-12 <= dx[j] <= hi + 1e-12
                and abs(self.velocities[j] - v1) <= dv + 1e-12]

    def step(self, index: int, back, v1: float, v2: float, after: float | None,
             joinable: list[int], defer: bool = False):
        """Step ``index`` from ``back`` at apex velocity ``v1`` [m/s]: onto the old foothold
        of ``joinable`` that is feasible (at its old apex velocity) with the least total cost
        (this step's and the old plan's from there on), else onto the
        best new foothold at ``v2``; its transition past ``after`` [m] when given. The old
        footholds are evaluated first, in a landscape of their own; the grid only when none of
        them re-joins. The chosen one is then recorded by the exact methods (``defer``: chosen
        on its first evaluation, its record left to :func:`~planner.planners.replan_records.
        records`). Returns (old index or None, StepRecord or Pending), or (None, GridResult)
        when nothing is feasible."""
        started = time.perf_counter()
        back = np.asarray(back, float)
        if joinable:
            found = self._rejoin(index, back, v1, after, joinable, defer)
            if found is not None:
                return found
        return None, self._new(index, back, v1, v2, after, started, defer)

    def _landscape(self, back, feet, v1: float, v_front, slopes, allowed):
        return cost_landscape(self.plan.path, back, feet, v1, v_front, self.model,
                              back_slope=float(self.terrain.slope(back[0])),
                              front_slopes=slopes, allowed=allowed)

    def _reuse(self) -> bool:
        """Whether the search's own evaluation is the record's first resolution."""
        return (self.model.phase, self.model.transition) == ("exact", "root")

    def _rejoin(self, index: int, back, v1: float, after: float | None, joinable: list[int],
                defer: bool = False):
        """(old index, StepRecord) of the cheapest re-joined plan whose step onto an old
        foothold of ``joinable`` is usable, or None."""
        path, terrain = self.plan.path, self.terrain
        land = self._landscape(back, self.footholds[joinable], v1, self.velocities[joinable],
                               self.old_slopes[joinable], self.old_allowed[joinable])
        cost = land.cost if after is None else np.where(switch_x(land) > after, land.cost,
                                                         np.nan)
        rows = [(float(cost[row]) + float(self.tail_cost[j]), row, j)
                for row, j in enumerate(joinable) if np.isfinite(cost[row])]
        reuse = self._reuse()
        # (one candidate: its landscape is its row, without a copy)
        row_of = (lambda row: land) if len(joinable) == 1 else \
            (lambda row: land.take(slice(row, row + 1)))
        for _total, row, j in sorted(rows):      # the cheapest re-joined plan first
            v_old = float(self.velocities[j])
            if defer:
                first = row_of(row)
                if self._usable(first, after):
                    return j, Pending(index, back.copy(), self.footholds[j].copy(), v1, v_old,
                                      first, None)
                continue
            final = evaluate_step(path, terrain, back, self.footholds[j], v1, v_old,
                                  self.exact_model,
                                  row_of(row) if reuse else None, warm=True)
            if self._usable(final, after):
                return j, StepRecord(index, back.copy(), self.footholds[j].copy(),
                                     float(final.cost[0]), transition_state(final), v1, v_old,
                                     contact=step_contact(final, terrain),
                                     double_support=double_support_state(final))
        return None

    def _new(self, index: int, back, v1: float, v2: float, after: float | None, started,
             defer: bool = False):
        """The StepRecord of the best new foothold at ``v2`` (the grid of the step window), or
        the GridResult when none is usable."""
        problem, path, terrain = self.problem, self.plan.path, self.terrain
        gait, solver, model = problem.gait, problem.solver, self.model
        feet, slopes = self.window(float(back[0]))
        n = len(feet)
        allowed = np.ones(n, bool)
        if not n:
            feet = np.array([[back[0] + model.step_length[1], float(terrain.height(back[0]))]])
            slopes, allowed, n = np.zeros(1), np.zeros(1, bool), 1
        grid_land = self._landscape(back, feet, v1, np.full(n, v2), slopes, allowed)
        cost = grid_land.cost if after is None else np.where(switch_x(grid_land) > after,
                                                             grid_land.cost, np.nan)
        reuse = self._reuse()
        pick = select(cost, grid_land.feet[:, 0] - back[0], gait.progress_weight,
                      solver.tie_break)
        grid = GridResult(grid_land, pick, time.perf_counter() - started)
        if pick is None:
            return grid
        chosen, refined, first = grid.foot, None, None
        if defer:
            first = chosen_row(terrain, grid, None)
            if not self._usable(first, after):
                return GridResult(grid_land, None, grid.seconds)
            return Pending(index, back.copy(), np.asarray(chosen, float), v1, v2, first, grid)
        if solver.foot_search == "nlp" and REFINE_NEW_FOOTHOLDS:
            refined = newton_search(path, terrain, back, v1, v2, model, grid,
                                    gait.progress_weight)
            chosen = refined.foot
            first = refined.chosen_landscape(terrain, grid) if reuse else None
        elif reuse:
            first = chosen_row(terrain, grid, None)
        final = evaluate_step(path, terrain, back, chosen, v1, v2, self.exact_model, first,
                              warm=True)
        if not self._usable(final, after) and not np.allclose(chosen, grid.foot, 0, 1e-12):
            chosen = np.asarray(grid.foot, float)
            final = evaluate_step(path, terrain, back, chosen, v1, v2, self.exact_model,
                                  chosen_row(terrain, grid, None) if reuse else None,
                                  warm=True)
        if not self._usable(final, after):
            return GridResult(grid_land, None, grid.seconds)
        return StepRecord(index, back.copy(), np.asarray(chosen, float),
                          float(final.cost[0]), transition_state(final), v1, v2,
                          grid_summary(grid), nlp_summary(refined) if refined else None,
                          LandscapeSummary.of(grid_land), (),
                          step_contact(final, terrain), double_support_state(final))

    @staticmethod
    def _usable(land, after: float | None) -> bool:
        return usable_after(land, after)

    # -- the replan ----------------------------------------------------------------------------
    def target(self, old_index: int) -> float:
        """The old plan's apex velocity [m/s] over foothold ``old_index`` (the last one's past
        the end): what the replanned velocities steer back to."""
        return float(self.velocities[min(old_index, len(self.velocities) - 1)])

    def replan(self, stance: int, x: float, xd: float, horizon: float,
               earliest: float | None = None) -> Plan:
        """The replan (:func:`replan`): its new steps' records refined together when the
        search's evaluations are the records' first resolution (else, or when one of them
        fails at the finer resolution, one step at a time)."""
        started = time.perf_counter()
        defer = self._reuse() and not (self.problem.solver.foot_search == "nlp"
                                       and REFINE_NEW_FOOTHOLDS)
        if defer:
            plan = self._replan(stance, x, xd, horizon, earliest, started, True)
            if plan is not None:
                return plan
        return self._replan(stance, x, xd, horizon, earliest, started, False)

    def _replan(self, stance: int, x: float, xd: float, horizon: float,
                earliest: float | None, started: float, defer: bool) -> Plan | None:
        gait = self.problem.gait
        back = self.footholds[stance].copy()
        v = apex_velocity_through(self.plan.path, back, x, xd, stance=stance,
                                  probe=self.probe(stance))
        after = float(x) if x > back[0] else None
        if earliest is not None and (after is None or earliest > after):
            after = float(earliest)
        first_after = after
        new: list = []                # the new steps (StepRecord, or Pending when deferred)
        velocities = [v]
        warnings: list[str] = []
        full = math.isinf(horizon)
        chosen = (StepRecord, Pending)

        def made() -> list[StepRecord] | None:
            if not defer:
                return new
            return records(new, self.plan.path, self.terrain, self.exact_model, first_after)

        k = 0
        while back[0] < gait.goal_x - 1e-12:
            k += 1
            if k > gait.max_steps:
                raise InfeasibleError(f"cannot recover: goal x={gait.goal_x} m not reached "
                                      f"within max_steps={gait.max_steps}", step=k)
            target = self.target(stance + k)
            if not full and k > horizon:
                warnings.append(f"replan: the old plan was not re-joined within "
                                f"{horizon:g} steps; planned again to the goal")
                full = True
            if full and self._in_range(v, target):
                steps = made()
                if steps is None:
                    return None
                tail = self.tail(back, v, stance + k, k)
                steps = steps + list(tail.steps)
                velocities.extend(s.v_front for s in tail.steps)
                warnings.extend(tail.warnings)
                return self._plan(stance, steps, velocities, warnings, started, "goal")
            joinable = [] if full else self.joinable(back, v, stance + 1)
            found = None
            # (fractions of the change allowed this step: of the capped one, so that each
            # fraction tries another velocity)
            full_step = velocity_schedule_step(v, target, gait.max_velocity_change) - v
            for fraction in CHANGE_FRACTIONS:
                v2 = v + fraction * full_step
                j, found = self.step(k, back, v, v2, after, joinable, defer)
                if isinstance(found, chosen):
                    break
                joinable = []
            if not isinstance(found, chosen):
                raise self._stuck(k, stance, x, xd, back, found)
            new.append(found)
            velocities.append(found.v_front)
            if j is not None:
                steps = made()
                if steps is None:
                    return None
                for i, old in enumerate(self.plan.steps[j:]):
                    steps.append(replace(old, index=k + 1 + i))
                    velocities.append(old.v_front)
                return self._plan(stance, steps, velocities, warnings, started, "rejoined")
            back, v, after = found.front.copy(), found.v_front, None
        steps = made()
        if steps is None:
            return None
        return self._plan(stance, steps, velocities, warnings, started, "free")

    def _in_range(self, v: float, target: float) -> bool:
        """Whether the velocity ``v`` [m/s] lets the plan's own planner take over: the gait's
        range holds it, or (given velocities) it is the target."""
        rng = self.problem.gait.velocity_range
        if rng is None:
            return abs(v - target) <= 1e-12
        return rng[0] - 1e-12 <= v <= rng[1] + 1e-12

    def tail(self, back, v: float, old_index: int, first_index: int) -> Plan:
        """The plan's own planner from foothold ``back`` at apex velocity ``v`` to the goal
        (steps numbered from ``first_index``)."""
        gait = self.problem.gait
        if gait.velocity_range is not None:
            tail_gait = replace(gait, first_foot=float(back[0]), start_velocity=float(v))
        elif gait.apex_velocities is not None:
            given = gait.apex_velocities
            tail_gait = replace(gait, first_foot=float(back[0]), apex_velocities=tuple(
                given[min(i + old_index - 1, len(given) - 1)]
                for i in range(max(len(given) - old_index + 1, 1))))
        else:
            tail_gait = replace(gait, first_foot=float(back[0]))
        tail_problem = replace(self.problem, gait=tail_gait)
        try:
            tail = solve(tail_problem, path_plan=self.plan.path, cost=self.plan.cost,
                         limits=self.plan.limits, planner=self.plan.planner)
        except InfeasibleError as exc:
            raise InfeasibleError(f"cannot recover: from foothold x={back[0]:.4f} m at "
                                  f"{v:.3f} m/s to the goal: {exc}", step=exc.step) from exc
        if not np.allclose(tail.first_foot, back, 0, 1e-12):
            raise InfeasibleError(f"cannot recover: the foothold x={back[0]:.4f} m is off the "
                                  "terrain's height there", step=first_index)
        return replace(tail, steps=tuple(replace(s, index=first_index + i)
                                         for i, s in enumerate(tail.steps)))

    def _stuck(self, k: int, stance: int, x: float, xd: float, back, grid) -> InfeasibleError:
        lo, hi = back[0] + self.model.step_length[0], back[0] + self.model.step_length[1]
        land = grid.landscape
        counts = land.reason_counts()
        why = "; ".join(f"{n} {r}" for r, n in counts.items())
        if k == 1:
            what = (f"cannot recover: xdot {xd:.3g} m/s at x {x:.4f} m over foothold {stance}: "
                    f"no foothold in [{lo:.4f}, {hi:.4f}] m carries it to the next apex")
        else:
            what = (f"cannot recover: replanned step {k}: no feasible foothold from "
                    f"x={back[0]:.4f} m in [{lo:.4f}, {hi:.4f}] m")
        return InfeasibleError(f"{what} ({len(land.feet)} candidates: {why})", step=k,
                               reasons=counts)

    def _plan(self, stance: int, steps, velocities, warnings, started, how: str) -> Plan:
        """The replanned Plan: its spec the old one's, starting on the stance foothold, with
        the apex velocities it holds (given per foothold, or a range that holds them)."""
        gait = self.problem.gait
        first = self.footholds[stance]
        v = tuple(float(u) for u in velocities)
        if gait.velocity_range is None:
            new_gait = replace(gait, first_foot=float(first[0]), apex_velocities=v)
        else:
            lo, hi = gait.velocity_range
            new_gait = replace(gait, first_foot=float(first[0]), start_velocity=v[0],
                               apex_velocity=(min(lo, min(v)), max(hi, max(v))))
        problem = replace(self.problem, gait=new_gait)
        seconds = time.perf_counter() - started
        plan = self.plan
        return Plan(problem, plan.name, "ok", plan.path, tuple(steps), first.copy(), v[0], "",
                    plan.path_report, {"replan": seconds, "total": seconds}, None,
                    tuple(warnings), plan.planner, plan.cost_name, plan.limits, plan.cost)


#: Each thread's replanners by plan (a replanner keeps the step model and its search windows,
#: which the project's rule keeps per thread: :mod:`planner.caching`), held while the plan lives.
_LOCAL = threading.local()


def replanner_of(plan: Plan) -> Replanner:
    """The plan's :class:`Replanner` in this thread, built on first use and kept while the plan
    lives."""
    table = getattr(_LOCAL, "replanners", None)
    if table is None:
        table = _LOCAL.replanners = weakref.WeakKeyDictionary()
    found = table.get(plan)
    if found is None:
        found = table[plan] = Replanner.build(plan)
    return found


def _check(plan: Plan, stance, x, xd, horizon, earliest=None
           ) -> tuple[int, float, float, float]:
    if not isinstance(plan, Plan):
        raise SpecError(f"replan needs a planner.Plan, not {type(plan).__name__}", field="plan")
    if plan.problem is None:
        raise SpecError("the plan carries no spec (plan.json without 'spec'); replan a plan "
                        "written by planner solve", field="spec")
    if not plan.ok:
        raise SpecError(f"the plan's status is {plan.status!r}; only an ok plan is replanned",
                        field="status")
    n = len(plan.steps)
    if isinstance(stance, bool) or not isinstance(stance, (int, np.integer)) \
            or not 0 <= stance < n:
        raise SpecError(f"stance {stance!r} is not a foothold index with a step after it; "
                        f"give 0 to {n - 1}", field="stance")
    try:
        x, xd = float(x), float(xd)
    except (TypeError, ValueError):
        raise SpecError(f"x and xd must be numbers, not {x!r}, {xd!r}", field="x") from None
    if not (math.isfinite(x) and math.isfinite(xd)):
        raise SpecError(f"x and xd must be finite, not {x!r}, {xd!r}", field="x")
    if earliest is not None and not (isinstance(earliest, (int, float, np.floating))
                                     and not isinstance(earliest, bool)
                                     and math.isfinite(earliest)):
        raise SpecError(f"earliest {earliest!r} must be a finite x [m] or None",
                        field="earliest")
    lo, hi = plan.path.x_range
    if not lo <= x <= hi:
        raise SpecError(f"x {x:g} m is off the CoM path [{lo:g}, {hi:g}] m", field="x")
    if horizon is None:
        horizon = DEFAULT_HORIZON
    if isinstance(horizon, bool) or not (
            (isinstance(horizon, (int, np.integer)) and horizon >= 1) or horizon == math.inf):
        raise SpecError(f"horizon {horizon!r} must be an integer >= 1, or math.inf (plan "
                        "again to the goal)", field="horizon")
    return int(stance), x, xd, float(horizon)


def replan(plan: Plan, stance: int, x: float, xd: float, *, horizon: int | float | None = None,
           earliest: float | None = None, recovery: bool | float = False) -> Plan:
    """The plan from the measured CoM state (``x`` [m], ``xd`` [m/s]) over the stance foothold
    ``plan.footholds[stance]``.

    Parameters
    ----------
    plan
        An ok plan carrying its spec (planned, or loaded from plan.json).
    stance
        Index into ``plan.footholds`` of the foot on the ground (a step must follow it).
    x, xd
        The CoM's horizontal position [m] and velocity [m/s] now (z and zd are taken on the
        CoM path).
    horizon
        New footholds at most before re-joining the old plan (default
        :data:`DEFAULT_HORIZON`); ``math.inf``: the rest is planned again to the goal with the
        plan's own planner (see the module docstring and docs/replanning.md).
    earliest
        The first step's transition (the support switch to the next foothold) must lie past
        this x [m] (and past ``x`` in any case): a robot whose swing foot needs time to reach
        the new foothold (:mod:`planner.sim.replanning`). None: past ``x`` only.
    recovery
        Where no step that meets ``gait.min_swing_time`` carries the state, or where the
        replanned apex velocity does not come back to the old plan's, plan again with
        recovery steps whose swing may take
        :data:`~planner.planners.replan_recovery.RECOVERY_SWING` of it (True), or ``recovery``
        seconds (a number: the simulation gives half its first plan's floor, so that replans
        of replanned plans do not cut it again); the new plan's spec says so (a light-legged
        robot takes them); kept if it comes back closer, with a warning. False: the plan's
        limit holds, and a plan that cannot come back says so in a warning.

    Returns
    -------
    Plan
        Starting on ``plan.footholds[stance]`` with ``apex_velocity`` that of the phase curve
        through (x, xd) (possibly outside the spec's velocities); its spec's gait starts there
        and gives its apex velocities (per foothold, or a range widened to hold them), so it
        certifies (:meth:`Plan.verify`) and saves like any plan. Not yet certified.

    Raises
    ------
    SpecError
        Bad arguments (one line naming the argument).
    InfeasibleError
        No foothold carries the state to the next apex ("cannot recover: ..."), or a later
        step or the goal cannot be planned.
    """
    stance, x, xd, horizon = _check(plan, stance, x, xd, horizon, earliest)
    early = None if earliest is None else float(earliest)
    if not (isinstance(recovery, bool) or (isinstance(recovery, (int, float, np.floating))
                                            and math.isfinite(recovery) and recovery >= 0)):
        raise SpecError(f"recovery {recovery!r} must be True, False or a swing time floor >= 0 "
                        "[s]", field="recovery")
    relaxed = None if recovery is False else recovery_plan(
        plan, None if recovery is True else float(recovery))
    try:
        new = replanner_of(plan).replan(stance, x, xd, horizon, early)
    except InfeasibleError as exc:
        if relaxed is None or "gait.min_swing_time" not in str(exc):
            raise
        new = replanner_of(relaxed).replan(stance, x, xd, horizon, early)
        return with_warning(new, recovery_note(relaxed, plan))
    off = speed_left(new, plan)
    if off <= STEERED_TOL:
        return new
    if relaxed is not None:
        try:
            other = replanner_of(relaxed).replan(stance, x, xd, horizon, early)
        except InfeasibleError:
            other = None
        if other is not None and speed_left(other, plan) < off:
            return with_warning(other, recovery_note(relaxed, plan))
    return with_warning(new, kept_note(new, plan, recovery is not False))
