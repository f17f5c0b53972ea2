"""The certificate's double supports (docs/math.md section 8, docs/double_support.md): each
step's both-feet-down interval as plan.json gives it, against the certificate's own time
integration of the sliding pivot (:meth:`planner.certify.integration.Trajectory.run_double`),
and both legs' forces there.

Checks: ``double_support`` (every step carries one when ``gait.double_support`` > 0 and none
when it is 0; the integrated time from ``x_td`` to ``x_lo`` is the
spec's duration, a moved ``x_td`` fails here; the integrated touchdown and lift-off times are
``t_td`` and ``t_lo``), ``double_support_liftoff`` (``x_lo`` is the step's transition x) and
``double_support_normal_force``, ``_friction``, ``_leg_length`` (each leg pushes, within the friction
cone of its foot's terrain, and within the leg length, on dense samples of both legs).
``min_swing_time``: every stance between two double supports keeps one foot alone on the
ground (the other foot's swing) for at least ``gait.min_swing_time`` (null resolved), by the
certificate's integrated times and by the plan's own ``t_td``/``t_lo`` (docs/min_swing.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.dynamics import G
from .checks import Worst, check, rounding

#: Integrated vs planned time [s] (the certificate's TIME_TOL).
DS_TIME_TOL = 1e-6
#: Slack on the per-leg limits between the planner's nodes (the certificate's).
DS_FORCE_TOL = 1e-6
DS_FRICTION_TOL = 1e-6
DS_LEG_TOL = 1e-6
#: Samples per integrator step of a double support [-].
DS_SAMPLES = 8


def planned_touchdown(step) -> float | None:
    """A document step's ``double_support.x_td``, None without one (or unreadable)."""
    ds = step.double_support
    v = None if ds is None else ds.get("x_td")
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _time(ds, key) -> float:
    v = ds.get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def double_support_checks(doc, problem, events, traj, feet, scale: float) -> dict[str, dict]:
    """``events`` maps a step's position to its integrated (t at x_td, t at x_lo) [s from the
    plan's start]; ``traj`` holds the double-support legs."""
    duration = None if problem is None else float(problem.gait.double_support)
    w, lift = Worst(), Worst()
    for k, s in enumerate(doc.steps):
        ds, where = s.double_support, f"{s.where}.double_support"
        if ds is None:
            if duration is not None and duration > 0:
                w.see(math.inf, where, "spec.gait.double_support > 0")
            continue
        if duration is not None and duration == 0:
            w.see(math.inf, where, "spec.gait.double_support = 0: the instant switch")
        x_lo = _time(ds, "x_lo")
        # the back foot lifts off at the transition [m]
        lift.see(abs(x_lo - s.x), f"{where}.x_lo", "the step's transition x")
        got = events.get(k)
        if got is None:
            w.see(math.nan, f"{where}.x_td", "not integrated")
            continue
        t_td, t_lo = got
        if duration is not None:
            w.see(abs((t_lo - t_td) - duration), f"{where}.x_td",
                  "the integrated time from x_td to x_lo vs spec.gait.double_support")
        w.see(abs(_time(ds, "t_td") - t_td), f"{where}.t_td", "the integrated touchdown time")
        w.see(abs(_time(ds, "t_lo") - t_lo), f"{where}.t_lo", "the integrated lift-off time")
    out = {"double_support": w.entry(DS_TIME_TOL, enforced=bool(doc.steps),
                                     note="|planned - integrated| [s]"),
           "double_support_liftoff": lift.entry(rounding(1e-12, scale),
                                                note="|x_lo - transition x| [m]")}
    out.update(_force_checks(doc, problem, traj, feet))
    out["min_swing_time"] = swing_time_check(doc, problem, events)
    return out


def swing_time_check(doc, problem, events) -> dict:
    """``min_swing_time``: the shortest single support [s] of a stance between two double
    supports (from the back foot's lift-off of step k-1 to the front foot's touchdown of step
    k, integrated and as planned) against ``gait.min_swing_time``; the field of a stance that
    falls short is the touchdown that ends it."""
    floor = None if problem is None else float(problem.gait.swing_time_floor)
    short, seen = Worst(), False
    for k in range(1, len(doc.steps)):
        back, front = doc.steps[k - 1].double_support, doc.steps[k].double_support
        if back is None or front is None:
            continue
        seen = True
        where = f"{doc.steps[k].where}.double_support.t_td"
        planned = _time(front, "t_td") - _time(back, "t_lo")
        got = (events.get(k - 1), events.get(k))
        integrated = math.nan if None in got else got[1][0] - got[0][1]
        for t, against in ((integrated, "the integrated single support"),
                           (planned, "the planned single support (t_td - previous t_lo)")):
            short.see(-t if floor is None else floor - t, where, against)
    if floor is None or not seen:
        return short.entry(None if floor is None else 0.0, enforced=False,
                           note="no spec" if floor is None else "no stance between two "
                                "double supports")
    return short.entry(DS_TIME_TOL, enforced=floor > 0,
                       note=f"gait.min_swing_time {floor:g} s minus the single support [s]")


def _force_checks(doc, problem, traj, feet) -> dict[str, dict]:
    if not traj.double_legs:
        return {}
    robot = None if problem is None else problem.robot
    terrain = None if problem is None else problem.terrain
    linear = problem is not None and problem.gait.double_support_profile == "linear"
    normal, use, length = Worst(), Worst(), Worst()
    mu = None if robot is None else robot.friction
    for j, leg in traj.double_legs:
        s = doc.steps[j]
        ds = s.double_support
        x_td = float(ds["x_td"])
        inner = np.arange(DS_SAMPLES) / DS_SAMPLES
        ts = leg.knots
        t = np.append((ts[:-1, None] + inner[None, :] * np.diff(ts)[:, None]).ravel(), ts[-1])
        x, xd = leg.state(t)
        g, dg, d2g = (np.asarray(v, float) for v in traj.path.derivatives(x))
        u = np.clip((x - x_td) / (s.x - x_td), 0.0, 1.0)
        share = u if linear else u * u * (3.0 - 2.0 * u)
        b, f = np.asarray(feet[j], float), np.asarray(feet[j + 1], float)
        px, pz = (1 - share) * b[0] + share * f[0], (1 - share) * b[1] + share * f[1]
        lam = (d2g * xd * xd + G) / (g - pz - (x - px) * dg)
        for name, lam_i, p in (("back", (1 - share) * lam, b), ("front", share * lam, f)):
            where = f"{s.where}.double_support"
            lx, lz = x - p[0], g - p[1]
            fx, fz = lam_i * lx, lam_i * lz
            slope = 0.0 if terrain is None else float(terrain.slope(p[0]))
            norm = math.hypot(1.0, slope)
            n_force = (fz - slope * fx) / norm
            normal.see(max(0.0, -float(n_force.min())), where, f"the {name} leg's normal force")
            if mu is not None:
                tang = np.abs(lx + slope * lz)
                nrm = (lz - slope * lx)
                ratio = np.where(nrm > 0, tang / np.where(nrm > 0, nrm, 1.0), np.inf)
                loaded = lam_i > 0
                use.see(max(0.0, float(np.max(np.where(loaded, ratio, 0.0))) / mu - 1.0), where,
                        f"the {name} leg's friction use")
            if robot is not None and robot.leg_length is not None:
                length.see(max(0.0, float(np.hypot(lx, lz).max()) - robot.leg_length), where,
                           f"the {name} leg's length vs robot.leg_length")
    out = {"double_support_normal_force": normal.entry(DS_FORCE_TOL,
                                                       note="how far a leg pulls [m/s^2]")}
    if mu is not None:
        out["double_support_friction"] = use.entry(DS_FRICTION_TOL,
                                                   note="friction use above 1 on a leg")
    if robot is not None and robot.leg_length is not None:
        out["double_support_leg_length"] = length.entry(DS_LEG_TOL,
                                                        note="a leg's excess length [m]")
    return out
