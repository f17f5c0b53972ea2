"""Planning far from the origin: in coordinates relative to the problem's start.

Rounding grows with the coordinates: at x = 1e6 m a double resolves 1.2e-10 m, and the
searches' window-bound tests and the NLP's stopping rules, made for coordinates of metres, lose
candidates and iterations there. A problem whose start lies farther than :data:`FAR` from the
origin is planned moved so that its start is the origin (terrain, no-step zones, waypoints,
first foothold and goal moved alike: the dynamics and the step cost do not change under a
translation), and the plan moved back. Nearer problems are planned as given, bit for bit as
before.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np

from ..errors import InfeasibleError
from ..geometry.hermite import HermiteSegment
from ..geometry.path import ComPath
from ..geometry.terrain import Terrain
from ..results.plan import Plan
from ..results.records import LandscapeSummary, StepRecord
from ..spec.loader import load_problem

__all__ = ["FAR", "offset", "moved_problem", "moved_plan", "moved_error", "moved_progress"]

#: Distance of the start from the origin [m] beyond which a problem is planned relative to
#: its start.
FAR = 1000.0


def offset(problem) -> tuple[float, float] | None:
    """``(dx, dz)``, the start of ``problem`` (the first CoM waypoint), when it lies farther
    than :data:`FAR` from the origin and the problem can be moved (a polyline terrain); else
    None."""
    start = problem.com_path.start
    dx, dz = float(start.x), float(start.z)
    if max(abs(dx), abs(dz)) <= FAR or not isinstance(problem.terrain, Terrain):
        return None
    return dx, dz


def moved_problem(problem, dx: float, dz: float):
    """``problem`` moved by ``(-dx, -dz)``: its start at the origin."""
    d = copy.deepcopy(problem.to_dict())
    d["terrain"]["points"] = [[x - dx, z - dz] for x, z in d["terrain"]["points"]]
    d["terrain"]["no_step"] = [[a - dx, b - dx] for a, b in d["terrain"]["no_step"]]
    for w in [d["com_path"]["start"]] + d["com_path"]["waypoints"]:
        w["x"] -= dx
        if w.get("z") is not None:
            w["z"] -= dz
    d["gait"]["first_foot"] -= dx
    d["gait"]["goal_x"] -= dx
    return replace(load_problem(d), source=problem.source)


def _point(p, d) -> np.ndarray:
    return np.asarray(p, float) + d


def _step(s: StepRecord, d: np.ndarray) -> StepRecord:
    tr = replace(s.transition, x=s.transition.x + d[0], z=s.transition.z + d[1])
    land = s.landscape
    if land is not None:
        land = LandscapeSummary(land.x + d[0], land.z + d[1], land.cost, land.reason)
    ds = s.double_support
    if ds is not None:       # times are the step's own: only its x moves
        ds = replace(ds, x_td=ds.x_td + d[0], x_lo=ds.x_lo + d[0])
    return replace(s, back=_point(s.back, d), front=_point(s.front, d), transition=tr,
                   grid=None if s.grid is None else replace(s.grid, to=_point(s.grid.to, d)),
                   nlp=None if s.nlp is None else replace(s.nlp, to=_point(s.nlp.to, d)),
                   landscape=land, double_support=ds)


def moved_plan(plan: Plan, problem, dx: float, dz: float) -> Plan:
    """A plan of :func:`moved_problem` moved back by ``(dx, dz)``, for ``problem`` (its
    fallback too); its certificate (if any) is dropped: it is certified where it now lies."""
    d = np.array([dx, dz])
    path = ComPath(tuple(HermiteSegment.make(_point(seg.p0, d), _point(seg.p1, d), seg.m0,
                                             seg.m1) for seg in plan.path.segments))
    report = plan.path_report
    if report.waypoint_z:
        report = replace(report, waypoint_z=tuple(z + dz for z in report.waypoint_z))
    message = plan.message
    if not plan.ok and message:
        message += f" (x and z in this message relative to the start x={dx:g}, z={dz:g} m)"
    fallback = None if plan.fallback is None else moved_plan(plan.fallback, problem, dx, dz)
    return replace(plan, problem=problem, path=path, path_report=report,
                   steps=tuple(_step(s, d) for s in plan.steps),
                   first_foot=_point(plan.first_foot, d), message=message, verification=None,
                   fallback=fallback)


def moved_error(exc: InfeasibleError, problem, dx: float, dz: float) -> InfeasibleError:
    """``exc`` of the moved problem, its partial plan moved back."""
    partial = exc.partial
    if isinstance(partial, Plan):
        partial = moved_plan(partial, problem, dx, dz)
    note = f" (x and z relative to the start x={dx:g}, z={dz:g} m)"
    return InfeasibleError(str(exc) + note, step=exc.step, reasons=exc.reasons,
                           partial=partial)


def moved_progress(progress, dx: float, dz: float):
    """``progress(i, step)`` told each step moved back by ``(dx, dz)``."""
    if progress is None:
        return None
    d = np.array([dx, dz])
    return lambda i, step: progress(i, _step(step, d))
