"""The sequential footstep loop (the paper's Algorithm 1), end to end.

corridor -> minimum-length CoM path -> from F0, repeatedly: the cost landscape over the step
window (grid), the NLP optimum warm-started from it, the selected foothold; until a foothold
reaches ``goal_x`` or no candidate is feasible.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import replace
from typing import Callable

import numpy as np

from ..errors import InfeasibleError
from ..step.foot_nlp import FootholdNLP, window_pieces
from ..step.landscape import StepModel, cost_landscape
from ..geometry.hermite import HermiteSegment
from ..geometry.path import ComPath
from ..results.plan import Plan, StepRecord
from ..step.search import GridResult, NlpResult, grid_search, nlp_search

ProgressFn = Callable[[int, StepRecord], None]


def step_model(problem) -> StepModel:
    """The StepModel of a problem's robot and solver options."""
    robot, solver = problem.robot, problem.solver
    return StepModel(phase=solver.phase, transition=solver.transition,
                     perturbation_steps=solver.perturbation_steps,
                     step_length=tuple(robot.step_length), leg_length=robot.leg_length,
                     friction=robot.friction, unilateral=True)


def apex_velocity(gait, foot_index: int) -> float:
    """Apex velocity [m/s] over foothold ``foot_index`` (0 is F0); see ``Gait.apex_velocity_at``."""
    return float(gait.apex_velocity_at(foot_index))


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


def build_foothold_nlp(problem, path) -> FootholdNLP:
    """The foothold NLP for a problem's structure (built once, re-solved every step)."""
    robot = problem.robot
    return FootholdNLP(window_pieces(path, robot.step_length[1]),
                       leg_length=robot.leg_length is not None,
                       friction=robot.friction is not None,
                       unilateral=True,
                       max_iter=problem.solver.ipopt_max_iter)


def _grid_dict(g: GridResult) -> dict:
    return {"to": [float(v) for v in g.foot], "cost": float(g.cost), "evaluated": g.evaluated,
            "seconds": float(g.seconds)}


def _nlp_dict(n: NlpResult) -> dict:
    return {"to": [float(v) for v in n.foot], "cost": float(n.cost), "status": n.status,
            "seconds": float(n.seconds), "solves": n.solves, "iterations": n.iterations,
            "used": bool(n.improved), "statuses": list(n.statuses)}


def _landscape_dict(g: GridResult) -> dict:
    land = g.landscape
    return {"x": [float(v) for v in land.feet[:, 0]], "z": [float(v) for v in land.feet[:, 1]],
            "cost": [None if not np.isfinite(c) else float(c) for c in land.cost],
            "reason": [int(r) for r in land.reason]}


def solve(problem, progress: ProgressFn | None = None, path_plan=None,
          nlp: FootholdNLP | None = None) -> Plan:
    """Plan the CoM path and the footholds of ``problem``.

    Parameters
    ----------
    problem
        A :class:`planner.spec.Problem` (see :func:`planner.load_problem`).
    progress
        Called as ``progress(step_index, step)`` after every step.
    path_plan, nlp
        Reuse an already planned CoM path or a built foothold NLP (sweeps, replanning).

    Notes
    -----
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
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    if path_plan is None:
        from ..compath.planning import plan_com_path
        try:
            path_plan = plan_com_path(problem.terrain, problem.robot, problem.com_path,
                                      method=problem.solver.path_search,
                                      max_iter=problem.solver.ipopt_max_iter)
        except InfeasibleError as exc:
            # Nothing is planned yet: keep F0 and the waypoints' chords (marked unplanned).
            f0 = np.array([problem.gait.first_foot,
                           float(problem.terrain.height(problem.gait.first_foot))])
            timings["total"] = time.perf_counter() - t_start
            partial = Plan(problem, problem.name, "infeasible", chord_path(problem), (), f0,
                           apex_velocity(problem.gait, 0), f"CoM path: {exc}", {"planned": False},
                           dict(timings))
            raise InfeasibleError(f"CoM path: {exc}", reasons=exc.reasons,
                                  partial=partial) from exc
    timings["path"] = time.perf_counter() - t_start
    path = path_plan.path
    terrain, gait, solver = problem.terrain, problem.gait, problem.solver
    model = step_model(problem)
    # the plan records every step as evaluated by the exact methods, whichever method searched
    exact_model = replace(model, phase="exact", transition="root")
    use_nlp = solver.foot_search == "nlp"
    if use_nlp and nlp is None:
        t0 = time.perf_counter()
        nlp = build_foothold_nlp(problem, path)
        timings["nlp_build"] = time.perf_counter() - t0
    f0 = np.array([gait.first_foot, float(terrain.height(gait.first_foot))])
    report = _path_report(path_plan)
    steps: list[StepRecord] = []
    plan_warnings: list[str] = []
    if problem.robot.step_length[0] == 0 and gait.progress_weight == 0:
        msg = ("robot.step_length has a minimum of 0 and gait.progress_weight is 0: S tends to 0 "
               "with the step, so the minimum-energy rule takes very short steps; give a positive "
               "minimum or a progress weight")
        plan_warnings.append(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=2)

    def make_plan(status: str, message: str = "") -> Plan:
        timings["total"] = time.perf_counter() - t_start
        return Plan(problem, problem.name, status, path, tuple(steps), f0, apex_velocity(gait, 0),
                    message, report, dict(timings), None, tuple(plan_warnings))

    back = f0
    t_loop = time.perf_counter()
    for i in range(1, gait.max_steps + 1):
        v1, v2 = apex_velocity(gait, i - 1), apex_velocity(gait, i)
        grid = grid_search(path, terrain, back, v1, v2, model, solver.grid_step,
                           gait.progress_weight, solver.tie_break)
        if grid.index is None:
            counts = grid.landscape.reason_counts()
            why = "; ".join(f"{n} {r}" for r, n in counts.items())
            message = (f"step {i}: no feasible foothold from x={back[0]:.4f} m in "
                       f"[{back[0] + model.step_length[0]:.4f}, {back[0] + model.step_length[1]:.4f}] m "
                       f"({grid.evaluated} candidates: {why}); {_fix_hint(counts)}")
            plan = make_plan("infeasible", message)
            raise InfeasibleError(message, step=i, reasons=counts, partial=plan)
        step_warnings: list[str] = []
        chosen, nlp_res = grid.foot, None
        if use_nlp:
            nlp_res = nlp_search(nlp, path, terrain, back, v1, v2, model, grid, gait.progress_weight)
            if nlp_res.statuses and not nlp_res.succeeded:
                msg = (f"step {i}: Ipopt did not converge ({', '.join(nlp_res.statuses)}); "
                       f"kept the grid foothold")
                step_warnings.append(msg)
                warnings.warn(msg, RuntimeWarning, stacklevel=2)
            chosen = nlp_res.foot
        final = _evaluate(path, terrain, back, chosen, v1, v2, exact_model)
        if not _usable(final) and use_nlp and not np.allclose(chosen, grid.foot, 0, 1e-12):
            msg = (f"step {i}: the NLP foothold x={chosen[0]:.4f} m fails the exact "
                   f"evaluation ({final.reasons()[0]}); kept the grid foothold")
            step_warnings.append(msg)
            warnings.warn(msg, RuntimeWarning, stacklevel=2)
            chosen = np.asarray(grid.foot, float)
            final = _evaluate(path, terrain, back, chosen, v1, v2, exact_model)
        if not _usable(final):
            why = "non-finite cost or state" if final.feasible[0] else final.reasons()[0]
            if (model.phase, model.transition) == ("exact", "root"):
                fix = "use a finer solver.grid_step, or relax the limit named"
            else:
                fix = ("use solver.phase: exact and solver.transition: root, or raise "
                       "solver.perturbation_steps")
            message = (f"step {i}: the foothold x={chosen[0]:.4f} m chosen with "
                       f"phase={model.phase}, transition={model.transition} is infeasible "
                       f"under the exact dynamics ({why}); {fix}")
            plan = make_plan("infeasible", message)
            raise InfeasibleError(message, step=i, reasons={why: 1}, partial=plan)
        tr = final.transitions
        transition = {"x": float(tr.x[0]), "z": float(tr.z[0]), "xdot": float(tr.xd[0]),
                      "zdot": float(tr.zd[0]), "t_back": float(tr.t_back[0]),
                      "t_front": float(tr.t_front[0])}
        record = StepRecord(i, back.copy(), np.asarray(chosen, float).copy(), float(final.cost[0]),
                            transition, v1, v2, _grid_dict(grid),
                            _nlp_dict(nlp_res) if nlp_res else None, _landscape_dict(grid),
                            tuple(step_warnings))
        steps.append(record)
        plan_warnings.extend(step_warnings)
        if progress is not None:
            progress(i, record)
        back = record.front
        if back[0] >= gait.goal_x - 1e-12:
            timings["steps"] = time.perf_counter() - t_loop
            return make_plan("ok")
    timings["steps"] = time.perf_counter() - t_loop
    message = (f"goal x={gait.goal_x} m not reached within max_steps={gait.max_steps} (last "
               f"foothold x={back[0]:.4f} m); raise gait.max_steps or move gait.goal_x back")
    plan = make_plan("infeasible", message)
    raise InfeasibleError(message, step=gait.max_steps, partial=plan)


#: The record of a chosen step is evaluated, then re-evaluated with ``RECORD_REFINE`` times as
#: many panels per path piece until the two agree (at most ``RECORD_MAX_SUBDIVIDE``): their
#: times [s], velocities [m/s] and transition x [m] must differ by less than ``RECORD_TOL``.
RECORD_REFINE = 4
RECORD_MAX_SUBDIVIDE = 4096
RECORD_TOL = 1e-9


#: What to change for each reason a candidate foothold fails (planner.landscape's reasons).
_HINTS = {
    "singular contact geometry": "raise robot.com_offset (the CoM is too low over the feet)",
    "CoM stops or turns back": "raise the apex velocity or flatten the CoM path",
    "path folds back in x": "make the path headings point forward",
    "no transition": "bring the apex velocities of consecutive footholds closer, or change "
                     "robot.step_length",
    "outside the CoM path": "extend the CoM path beyond gait.goal_x",
    "not ahead of the back foot": "raise the minimum of robot.step_length",
    "step-length window": "widen robot.step_length",
    "leg length": "raise robot.leg_length or lower robot.com_offset",
    "negative normal force": "lower the apex velocity or flatten the CoM path",
    "friction cone": "raise robot.friction, lower the apex velocity or flatten the CoM path",
    "no-step zone": "widen robot.step_length to reach past the no-step zone, or move it",
}


def _fix_hint(counts: dict[str, int]) -> str:
    """What to change, for the most frequent reasons candidates failed."""
    hints = []
    for reason, _ in sorted(counts.items(), key=lambda kv: -kv[1]):
        for key, hint in _HINTS.items():
            if key in reason and hint not in hints:
                hints.append(hint)
    return "; ".join(hints[:2]) or "widen robot.step_length or change the CoM path"


def _evaluate(path, terrain, back, foot, v1: float, v2: float, model: StepModel):
    """The landscape of the single candidate ``foot`` (cost, transition, reason), no-step
    zones included.

    The phase curves are refined (more panels per path piece) until the transition state and
    the times agree to :data:`RECORD_TOL` between two resolutions, so that the record meets the
    certificate's accuracy whatever the resolution the search used (the propagation already
    grades its panels towards the apex, so the first refinement normally confirms it).
    """
    foot = np.asarray(foot, float)

    def at(subdivide: int):
        return cost_landscape(path, back, foot[None], v1, v2,
                              replace(model, subdivide=subdivide),
                              back_slope=float(terrain.slope(back[0])),
                              front_slopes=[float(terrain.slope(foot[0]))],
                              allowed=np.atleast_1d(np.asarray(terrain.allowed(foot[0]), bool)))

    def state(land) -> np.ndarray:
        tr = land.transitions
        return np.array([tr.x[0], tr.xd[0], tr.zd[0], tr.t_back[0], tr.t_front[0]], float)

    sub = model.subdivide
    land = at(sub)
    while _usable(land) and sub < RECORD_MAX_SUBDIVIDE:
        sub = min(sub * RECORD_REFINE, RECORD_MAX_SUBDIVIDE)
        finer = at(sub)
        if not _usable(finer):
            return finer
        converged = bool(np.max(np.abs(state(finer) - state(land))) <= RECORD_TOL)
        land = finer
        if converged:
            break
    return land


def _usable(land) -> bool:
    """The single candidate is feasible, with a finite cost and transition state."""
    tr = land.transitions
    values = [land.cost[0], tr.x[0], tr.z[0], tr.xd[0], tr.zd[0], tr.t_back[0], tr.t_front[0]]
    return bool(land.feasible[0] and np.all(np.isfinite(np.asarray(values, float))))


def _path_report(path_plan) -> dict:
    path = path_plan.path
    _, _, d2z = path.derivatives(np.linspace(*path.x_range, 2001))
    curvature = np.concatenate([np.abs(seg.curvature(np.linspace(0, 1, 201)))
                                for seg in path.segments])
    out = {"max_abs_d2z": float(np.max(np.abs(d2z))),       # [1/m] the path's g'' (dynamics)
           "max_curvature": float(np.max(curvature))}       # [1/m]
    for key in ("family_length", "nlp_length", "method_used", "nlp_status", "seconds"):
        if hasattr(path_plan, key):
            val = getattr(path_plan, key)
            out[key] = val if not isinstance(val, (np.floating, np.integer)) else float(val)
    if hasattr(path_plan, "waypoint_z"):
        out["waypoint_z"] = [float(z) for z in path_plan.waypoint_z]
    return out
