"""Where a measured CoM state stands on its stance foot's phase curves (docs/replanning.md).

The phase ODE is linear in ``w = xd^2`` (docs/math.md section 3), so every phase curve of a foot
on the CoM path is ``w(x) = w_apex * Phi(x) + Psi(x)`` with ``Phi`` and ``Psi`` fixed by the foot
and the path. Two propagations from the foot, at two apex velocities, give ``Phi`` and ``Psi``
at the measured x; the apex ``w`` of the curve through the measured (x, xd) follows in closed
form (:func:`apex_w_through`). A non-positive apex ``w`` means that the curve through the state
never passes over the foot with the CoM moving forward.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InfeasibleError
from ..geometry.path import ComPath
from ..phase.curves import propagate_exact

#: The two apex velocities [m/s] whose curves give ``Phi`` and ``Psi`` at the measured x.
PROBE_VELOCITIES = (1.0, 2.0)
#: Chebyshev nodes per panel and panels per path piece of those propagations (the exact
#: method at the records' accuracy: the apex w to ~1e-14 relative on the straight path).
PROBE_NODES, PROBE_SUBDIVIDE = 20, 4
#: Below this horizontal distance [m] from the foot, the state is at the apex: w_apex = xd^2.
AT_APEX = 1e-12


def _w_at(path: ComPath, foot: np.ndarray, v, x: float) -> np.ndarray:
    """w [m^2/s^2] at ``x`` on the curves of ``foot`` with apex velocities ``v`` (NaN where a
    curve fails before ``x``: singular contact, or the CoM stops)."""
    v = np.asarray(v, float)
    curves = propagate_exact(path, np.repeat(foot[None], len(v), axis=0), v, x,
                             nodes=PROBE_NODES, subdivide=PROBE_SUBDIVIDE)
    return np.where(curves.valid[:, -1], curves.w[:, -1], np.nan)


def apex_w_through(path: ComPath, foot, x: float, xd: float) -> float:
    """The apex ``w = v_apex^2`` [m^2/s^2] over ``foot`` of the phase curve through the CoM
    state (``x`` [m], ``xd`` [m/s]) on ``path``; NaN when the foot's curves fail between the
    foot and ``x`` (the contact is singular there: the path's tangent passes below the foot).

    The result may be <= 0: then no curve with a forward apex passes through the state.
    """
    foot = np.asarray(foot, float)
    if abs(x - foot[0]) <= AT_APEX:
        return float(xd * xd)
    a, b = PROBE_VELOCITIES
    wa, wb = _w_at(path, foot, [a, b], x)
    if not (np.isfinite(wa) and np.isfinite(wb)) or wb <= wa:
        return math.nan
    # w(x) = w_apex Phi + Psi: Phi = (wb - wa) / (b^2 - a^2), Psi = wa - a^2 Phi
    return float(a * a + (xd * xd - wa) * (b * b - a * a) / (wb - wa))


def apex_velocity_through(path: ComPath, foot, x: float, xd: float, *, stance: int = 0) -> float:
    """The apex velocity [m/s] over ``foot`` (foothold index ``stance``, for messages) of the
    phase curve through (``x``, ``xd``).

    Raises
    ------
    InfeasibleError
        The CoM moves backwards, or the curve through the state stalls before the apex (before
        the foot) or has no forward apex (past it), or the contact is singular between the foot
        and ``x``: no foothold can carry that state to the next apex.
    """
    foot = np.asarray(foot, float)
    where = (f"xdot {xd:.3g} m/s at x {x:.4f} m over foothold {stance} "
             f"(x={foot[0]:.4f} m)")
    if not xd > 0:
        raise InfeasibleError(f"cannot recover: {where}: the CoM does not move forward; "
                              "replanning needs xdot > 0", step=1)
    w = apex_w_through(path, foot, x, xd)
    if not math.isfinite(w):
        raise InfeasibleError(f"cannot recover: {where}: the stance's contact is singular "
                              "between the foot and the CoM (the path's tangent passes below "
                              "the foot)", step=1)
    if w <= 0:
        if x < foot[0]:
            why = "stalls before the apex of the stance foot"
        else:
            why = "has no forward apex over the stance foot"
        raise InfeasibleError(
            f"cannot recover: {where} {why} (apex xdot^2 {w:.3g} m^2/s^2 <= 0): it stalls "
            "before the apex of every candidate, so no foothold carries it to the next apex",
            step=1)
    v = math.sqrt(w)
    if x < foot[0] and not np.isfinite(_w_at(path, foot, [v], x)[0]):
        raise InfeasibleError(f"cannot recover: {where} stalls before the apex of the stance "
                              "foot: no foothold carries it to the next apex", step=1)
    return v


def velocity_schedule_step(v: float, target: float, max_change: float | None) -> float:
    """The next apex velocity [m/s] from ``v`` towards ``target``, changed by at most
    ``max_change`` [m/s] (None: no bound, the target at once)."""
    if max_change is None:
        return float(target)
    return float(v + min(max(target - v, -max_change), max_change))
