"""What every planner shares: the step model of a problem, the CoM path (or the partial plan
when none fits), the foothold refinement, and the exact record of a chosen step."""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Callable

import numpy as np

from ..compath.planning import PathPlan, plan_com_path
from ..errors import InfeasibleError
from ..geometry.hermite import HermiteSegment
from ..geometry.path import ComPath, graph_derivatives
from ..geometry.terrain import foothold_terrain
from ..model.limits import Limit
from ..results.plan import Plan
from ..results.records import DoubleSupportState, PathReport, StepRecord, TransitionState
from ..step.costs import StepCost
from ..step.landscape import Landscape, cost_landscape
from ..step.model import StepModel

if TYPE_CHECKING:     # casadi loads only with the Ipopt refinement
    from ..step.foot_nlp import FootholdNLP

ProgressFn = Callable[[int, StepRecord], None]


def notify(progress, phase: str, event: str, value: float | None = None) -> None:
    """Tell ``progress`` where planning is, if it listens: ``progress.phase(phase, event,
    value)`` with ``event`` ``"start"``, ``"advance"`` (``value`` the fraction done, 0 to 1) or
    ``"end"``. A plain ``progress(i, step)`` function is told only the steps."""
    hook = getattr(progress, "phase", None)
    if hook is not None:
        hook(phase, event, value)

#: The record of a chosen step is evaluated, then re-evaluated with ``RECORD_REFINE`` times as
#: many panels per path piece until the two agree (at most ``RECORD_MAX_SUBDIVIDE``): their
#: times [s], velocities [m/s] and transition x [m] must differ by less than ``RECORD_TOL``.
RECORD_REFINE = 4
RECORD_MAX_SUBDIVIDE = 4096
RECORD_TOL = 1e-9


#: Candidate steps per landscape evaluation at most (planner.planners.budget's memory estimate
#: assumes the same number).
BATCH_ROWS = 1024
#: Panels per landscape evaluation at most: its steps times the path pieces they span (a
#: batch's phase curves have one panel per piece the whole batch meets). The time per step is
#: least from about 400 to 640 steps within one piece; larger arrays leave the cache.
BATCH_PANELS = 640
#: The fixed cost of a landscape evaluation, in panels (of a step within one path piece):
#: consecutive groups of steps (by the pieces they span) share batches where that saves more.
MERGE_PANELS = 256


def step_model(problem, cost: StepCost | None = None, limits: tuple[Limit, ...] = ()) -> StepModel:
    """The StepModel of a problem's robot and solver options, with a user's cost and limits."""
    robot, solver = problem.robot, problem.solver
    model = StepModel(phase=solver.phase, transition=solver.transition,
                      perturbation_steps=solver.perturbation_steps,
                      step_length=tuple(robot.step_length), leg_length=robot.leg_length,
                      friction=robot.friction, unilateral=True,
                      transition_window=problem.gait.transition_bounds,
                      extra_limits=tuple(limits),
                      double_support=float(problem.gait.double_support),
                      double_support_profile=problem.gait.double_support_profile,
                      min_swing_time=float(problem.gait.swing_time_floor))
    return model if cost is None else replace(model, cost=cost)


def search_terrain(problem, path: ComPath):
    """The terrain the footstep searches see: the problem's, with no foothold within
    ``robot.foot_margin`` of a no-step zone or of a piece steeper than the friction cone, nor
    within ``robot.foot_radius`` of a vertex where the terrain turns by more than 10 degrees,
    nor beyond the CoM path's ends (:func:`planner.geometry.terrain.foothold_terrain`)."""
    robot = problem.robot
    return foothold_terrain(problem.terrain, robot.foot_margin, robot.friction, path.x_range,
                            float(robot.foot_radius or 0.0))


def apex_velocity(gait, foot_index: int) -> float:
    """Apex velocity [m/s] over foothold ``foot_index`` (0 is F0) of a gait whose velocities
    are given; see ``Gait.apex_velocity_at`` (with a range, see :func:`velocity_levels`)."""
    return float(gait.apex_velocity_at(foot_index))


def velocity_levels(gait, levels: int) -> np.ndarray:
    """The apex velocities [m/s] a grid-based planner tries over a velocity range:
    ``levels`` equally spaced values from v_min to v_max (``solver.velocity_levels``)."""
    v_min, v_max = gait.velocity_range
    return np.linspace(v_min, v_max, int(levels))


def first_velocity(gait) -> float:
    """The apex velocity over F0 when it is not a decision [m/s]: the given one, or with a
    range ``gait.start_velocity``, else the middle of the range (what a plan without steps
    records)."""
    if gait.velocity_range is None:
        return apex_velocity(gait, 0)
    if gait.start_velocity is not None:
        return float(gait.start_velocity)
    return 0.5 * (gait.velocity_range[0] + gait.velocity_range[1])


def first_foot(problem) -> np.ndarray:
    """F0: ``gait.first_foot`` on the terrain [m]."""
    x = problem.gait.first_foot
    return np.array([x, float(problem.terrain.height(x))])


def chord_path(problem) -> ComPath:
    """Straight chords through the start and the waypoints (free heights mid-corridor): what a
    partial plan shows when no CoM path fits."""
    spec, terrain = problem.com_path, problem.terrain
    c_mid = 0.5 * (problem.robot.com_offset[0] + problem.robot.com_offset[1])
    pts = [(spec.start.x, spec.start.z)] + [
        (w.x, w.z if w.z is not None else float(terrain.height(w.x)) + c_mid) for w in spec.waypoints]
    segs = []
    for a, b in zip(pts[:-1], pts[1:]):
        d = np.subtract(b, a)
        segs.append(HermiteSegment.make(a, b, d, d))
    return ComPath(tuple(segs))


def build_foothold_nlp(problem, path, model: StepModel | None = None) -> FootholdNLP:
    """The foothold NLP for a problem's structure (built once, re-solved every step)."""
    from ..step.foot_nlp import FootholdNLP, window_pieces   # casadi: the Ipopt refinement only
    model = step_model(problem) if model is None else model
    return FootholdNLP(window_pieces(path, problem.robot.step_length[1]), limits=model.limits,
                       cost=model.cost, max_iter=problem.solver.ipopt_max_iter)


def path_report(path: ComPath, path_plan: PathPlan | None = None) -> PathReport:
    """What plan.json reports of the CoM path beyond its pieces (how it was planned, when the
    planner planned it)."""
    # Sampled on every piece with both ends: |g''| and the curvature often peak at a joint,
    # where the two pieces' values differ (a grid over x would sample near it, not at it).
    s = np.linspace(0.0, 1.0, 401)
    d2z = np.concatenate([graph_derivatives(c, s)[2] for c in path.coeffs])
    curvature = np.concatenate([np.abs(seg.curvature(s)) for seg in path.segments])
    shape = {"max_abs_d2z": float(np.max(np.abs(d2z))),     # [1/m] the path's g'' (dynamics)
             "max_curvature": float(np.max(curvature))}     # [1/m]
    if path_plan is None:
        return PathReport("given", **shape)
    nlp_length = None if path_plan.nlp_length is None else float(path_plan.nlp_length)
    return PathReport("planned", **shape, family_length=float(path_plan.family_length),
                      nlp_length=nlp_length, method_used=path_plan.method_used,
                      nlp_status=path_plan.nlp_status,
                      seconds=tuple((k, float(v)) for k, v in path_plan.seconds.items()),
                      waypoint_z=tuple(float(z) for z in path_plan.waypoint_z))


@dataclass
class Context:
    """One planning run: the problem, its CoM path, step model, foothold refinement and the
    plan so far.

    Planners search footholds on ``terrain`` (:func:`search_terrain`: the problem's terrain
    with its keep-out zones), append to ``steps`` and ``warnings`` and finish with
    :meth:`plan`; ``timings`` [s] collect the phases of the run (``path``, ``nlp_build``,
    ``steps``, ``total``). ``foot_solver`` names the continuous refinement of the footholds
    (``newton``, or ``ipopt`` with ``nlp`` its built NLP), None for the grid alone.
    """

    problem: object
    planner: str
    path: ComPath
    path_plan: PathPlan | None       # None when the caller gave the path itself
    model: StepModel
    nlp: FootholdNLP | None
    progress: ProgressFn | None
    started: float
    timings: dict[str, float] = field(default_factory=dict)
    steps: list[StepRecord] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    terrain: object = None
    foot_solver: str | None = None

    def __post_init__(self) -> None:
        if self.terrain is None:
            self.terrain = search_terrain(self.problem, self.path)

    @property
    def exact_model(self) -> StepModel:
        """The model every chosen step is recorded with: exact phase, root transition."""
        return replace(self.model, phase="exact", transition="root")

    def notify(self, phase: str, event: str, value: float | None = None) -> None:
        """:func:`notify` the caller's progress."""
        notify(self.progress, phase, event, value)

    def warn(self, message: str) -> None:
        """Record a warning in the plan and raise it as a RuntimeWarning."""
        self.warnings.append(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)

    def plan(self, status: str, message: str = "", fallback: Plan | None = None) -> Plan:
        """The plan of what was planned so far (``fallback``: the plan to keep should it fail
        its certificate, :attr:`Plan.fallback`)."""
        self.timings["total"] = time.perf_counter() - self.started
        problem = self.problem
        v0 = self.steps[0].v_back if self.steps else first_velocity(problem.gait)
        return Plan(problem, problem.name, status, self.path, tuple(self.steps),
                    first_foot(problem), v0, message,
                    path_report(self.path, self.path_plan), dict(self.timings), None,
                    tuple(self.warnings), self.planner, self.model.cost.name,
                    self.model.extra_limits, self.model.cost, fallback=fallback)

    def fail(self, message: str, step: int | None = None, reasons=None) -> InfeasibleError:
        """The error that ends a run, holding the partial plan."""
        return InfeasibleError(message, step=step, reasons=reasons,
                               partial=self.plan("infeasible", message))


def plan_path(problem, started: float):
    """The problem's minimum-length CoM path; when none fits, the InfeasibleError raised holds
    a partial plan with F0 and the waypoints' chords (marked ``"planned": false``)."""
    try:
        return plan_com_path(problem.terrain, problem.robot, problem.com_path,
                             method=problem.solver.path_search,
                             max_iter=problem.solver.ipopt_max_iter, gait=problem.gait)
    except InfeasibleError as exc:
        timings = {"total": time.perf_counter() - started}
        partial = Plan(problem, problem.name, "infeasible", chord_path(problem), (),
                       first_foot(problem), first_velocity(problem.gait), f"CoM path: {exc}",
                       PathReport("none"), timings, planner=problem.solver.planner)
        raise InfeasibleError(f"CoM path: {exc}", reasons=exc.reasons, partial=partial) from exc


def evaluate_step(path, terrain, back, foot, v1: float, v2: float, model: StepModel,
                  first: Landscape | None = None, warm: bool = False) -> Landscape:
    """The landscape of the single candidate ``foot`` (cost, transition, reason), no-step
    zones included.

    The phase curves are refined (more panels per path piece) until the transition state and
    the times agree to :data:`RECORD_TOL` between two resolutions, so that the record meets the
    certificate's accuracy whatever the resolution the search used (the propagation already
    grades its panels towards the apex, so the first refinement normally confirms it).
    ``first`` is the foot's evaluation at ``model``'s resolution when the search made it
    already (a one-candidate landscape with ``model``, the terrain's slopes and the foot
    allowed): it is not evaluated again. ``warm``: each finer resolution's double-support
    Newton starts from the coarser one's solution (the same solution to its tolerances, fewer
    iterations).
    """
    foot = np.asarray(foot, float)

    def at(subdivide: int, guess=None):
        return cost_landscape(path, back, foot[None], v1, v2,
                              replace(model, subdivide=subdivide),
                              back_slope=float(terrain.slope(back[0])),
                              front_slopes=[float(terrain.slope(foot[0]))],
                              allowed=np.atleast_1d(np.asarray(terrain.allowed(foot[0]), bool)),
                              support_guess=guess)

    land = at(model.subdivide) if first is None else first
    last = [land]

    def finer(_rows, subdivide: int):
        support = last[0].support
        guess = (support.sig_td, support.sig_lo) if warm and support is not None else None
        last[0] = at(subdivide, guess)
        return last[0]

    return refined_records([land], finer, model.subdivide)[0]


def refined_records(lands: list[Landscape], at: Callable[[np.ndarray, int], Landscape],
                    subdivide: int) -> list[Landscape]:
    """The records of steps whose first evaluation (at ``subdivide`` panels per path piece) is
    ``lands`` (one-candidate landscapes): each usable one re-evaluated with
    :data:`RECORD_REFINE` times as many panels (at most :data:`RECORD_MAX_SUBDIVIDE`) until two
    resolutions agree to :data:`RECORD_TOL`, or the finer one is unusable (it is the record
    then). ``at(rows, subdivide)`` evaluates the steps ``rows`` (indices into ``lands``, in
    order) at a resolution, in one landscape."""
    lands = list(lands)
    todo = [i for i, land in enumerate(lands) if usable(land)]
    while todo and subdivide < RECORD_MAX_SUBDIVIDE:
        subdivide = min(subdivide * RECORD_REFINE, RECORD_MAX_SUBDIVIDE)
        finer = at(np.array(todo), subdivide)
        still = []
        for j, i in enumerate(todo):
            land = finer if len(todo) == 1 else finer.take([j])
            if usable(land) and not _record_tol(land, lands[i]):
                still.append(i)
            lands[i] = land
        todo = still
    return lands


def pieces_at(breaks: np.ndarray, x) -> np.ndarray:
    """The path piece holding each ``x`` [m] (the right-hand one at a joint), given the path's
    joints ``breaks`` (n + 1,)."""
    return np.clip(np.searchsorted(breaks, np.asarray(x, float), side="right") - 1, 0,
                   len(breaks) - 2)


def path_pieces(path: ComPath, x) -> np.ndarray:
    """:func:`pieces_at` on ``path``'s joints."""
    return pieces_at(np.asarray(path.x_breaks, float), x)


def batch_rows(pieces: int) -> int:
    """Steps per landscape batch at most, for steps spanning ``pieces`` path pieces."""
    return max(1, min(BATCH_ROWS, BATCH_PANELS // pieces))


def batch_cost(rows: int, pieces: int) -> int:
    """What ``rows`` steps spanning ``pieces`` path pieces cost in landscape batches, in
    panels: their panels and :data:`MERGE_PANELS` per batch."""
    return rows * pieces + MERGE_PANELS * -(-rows // batch_rows(pieces))


def batches(back_piece: np.ndarray, front_piece: np.ndarray, n_pieces: int):
    """The rows of steps (from a foot on path piece ``back_piece`` to one on ``front_piece``)
    in landscape batches: grouped by their first and last piece (a batch's phase curves have a
    panel for every piece any of its steps meets), in that order, consecutive groups joined
    where that costs less (:func:`batch_cost`), each group in near-equal batches of at most
    :func:`batch_rows`; each batch's rows in their order."""
    key = back_piece * (n_pieces + 1) + front_piece
    order = np.argsort(key, kind="stable")
    k = key[order]
    heads = np.flatnonzero(np.append(True, k[1:] != k[:-1]))
    tails = np.append(heads[1:], len(k))
    groups = []            # [first piece, last piece, rows, number of rows]
    for a, b in zip(heads, tails):
        lo, hi, n = int(k[a] // (n_pieces + 1)), int(k[a] % (n_pieces + 1)), int(b - a)
        if groups:
            g = groups[-1]
            lo_u, hi_u = min(g[0], lo), max(g[1], hi)
            if batch_cost(g[3] + n, hi_u - lo_u + 1) <= (batch_cost(g[3], g[1] - g[0] + 1)
                                                         + batch_cost(n, hi - lo + 1)):
                g[0], g[1], g[3] = lo_u, hi_u, g[3] + n
                g[2].append(order[a:b])
                continue
        groups.append([lo, hi, [order[a:b]], n])
    out = []
    for lo, hi, parts, n in groups:
        rows = np.sort(np.concatenate(parts)) if len(parts) > 1 else parts[0]
        out.extend(np.array_split(rows, -(-n // batch_rows(hi - lo + 1))))
    return out


def evaluate_steps(path, terrain, backs, feet, v1, v2, model: StepModel,
                   together: bool = False) -> list[Landscape]:
    """:func:`evaluate_step` of each step ``backs[i]`` -> ``feet[i]`` (n, 2) at the apex
    velocities ``v1[i]``, ``v2[i]``: the first resolution of every step in one landscape (a
    step's first evaluation only tells whether its refinement has converged), the refinements
    one step at a time (the same records, bit for bit), or ``together`` the steps still
    refining in one landscape per resolution (the same to rounding)."""
    backs = np.atleast_2d(np.asarray(backs, float))
    feet = np.atleast_2d(np.asarray(feet, float))
    v1, v2 = (np.broadcast_to(np.asarray(v, float), (len(feet),)) for v in (v1, v2))
    if not len(feet):
        return []
    back_slopes = np.asarray(terrain.slope(backs[:, 0]), float).reshape(-1)
    slopes = np.asarray(terrain.slope(feet[:, 0]), float).reshape(-1)
    allowed = np.asarray(terrain.allowed(feet[:, 0]), bool).reshape(-1)

    def at(rows, subdivide: int) -> Landscape:
        return cost_landscape(path, backs[rows], feet[rows], v1[rows], v2[rows],
                              replace(model, subdivide=subdivide), back_slope=back_slopes[rows],
                              front_slopes=slopes[rows], allowed=allowed[rows])

    everything = np.arange(len(feet))
    first = at(everything, model.subdivide)
    if not together:
        return [evaluate_step(path, terrain, backs[i], feet[i], float(v1[i]), float(v2[i]),
                              model, first=first.take([i])) for i in everything]
    return refined_records([first.take([i]) for i in everything], at, model.subdivide)


def _record_state(land: Landscape) -> np.ndarray:
    """The transition state and times of a one-candidate landscape, as the record compares
    them between resolutions (with a double support also its touchdown)."""
    st = transition_state(land)
    values = [st.x, st.xdot, st.zdot, st.t_back, st.t_front]
    if land.support is not None:
        ds = land.support
        values += [float(ds.x_td[0]), float(ds.t_td[0])]
    return np.array(values, float)


def _record_tol(finer: Landscape, coarser: Landscape) -> bool:
    """Whether two resolutions of a step agree to :data:`RECORD_TOL`."""
    return bool(np.max(np.abs(_record_state(finer) - _record_state(coarser))) <= RECORD_TOL)


def usable(land: Landscape) -> bool:
    """The single candidate is feasible, with a finite cost and transition state."""
    if not land.feasible[0]:
        return False
    st = transition_state(land)
    values = [land.cost[0], st.x, st.z, st.xdot, st.zdot, st.t_back, st.t_front]
    if land.support is not None:
        values += [land.support.x_td[0], land.support.t_td[0]]
    return bool(np.all(np.isfinite(np.asarray(values, float))))


def transition_state(land: Landscape) -> TransitionState:
    """The transition of a single-candidate landscape, as recorded in a step: with a double
    support the state at the back foot's lift-off (where support has passed to the front
    foot), ``t_back`` up to it."""
    if land.support is not None and land.feasible[0]:
        ds = land.support
        x, z, xd, zd = (a[0] for a in ds.liftoff)
        return TransitionState(float(x), float(z), float(xd), float(zd),
                               float(ds.t_lo[0]), float(ds.t_front[0]))
    tr = land.transitions
    return TransitionState(float(tr.x[0]), float(tr.z[0]), float(tr.xd[0]), float(tr.zd[0]),
                           float(tr.t_back[0]), float(tr.t_front[0]))


def double_support_state(land: Landscape) -> DoubleSupportState | None:
    """The double support of a single-candidate landscape, as recorded in a step (times from
    the apex over the back foot), or None without one."""
    if land.support is None:
        return None
    ds = land.support
    return DoubleSupportState(float(ds.x_td[0]), float(ds.x_lo[0]), float(ds.t_td[0]),
                              float(ds.t_lo[0]))
