"""Where a measured CoM state stands on its stance foot's phase curves (docs/replanning.md).

The phase ODE is linear in ``w = xd^2`` (docs/math.md section 3), so every phase curve of a foot
on the CoM path is ``w(x) = w_apex * Phi(x) + Psi(x)`` with ``Phi`` and ``Psi`` fixed by the foot
and the path. Two propagations from the foot, at two apex velocities, give ``Phi`` and ``Psi``
at the measured x; the apex ``w`` of the curve through the measured (x, xd) follows in closed
form (:func:`apex_w_through`). A non-positive apex ``w`` means that the curve through the state
never passes over the foot with the CoM moving forward.

A plan replanned again and again over the same stance foot keeps that foot's two probe curves
(:class:`StanceProbe`, over a step length each side of the foot): a state's ``Phi`` and ``Psi``
are then interpolated on them (spectrally, on the same nodes and panels) instead of propagated
again; a state outside them, or where they are not valid up to it, is propagated as before.
"""

from __future__ import annotations

import math

import numpy as np

from dataclasses import dataclass

from ..errors import InfeasibleError
from ..geometry.path import ComPath
from ..phase.curves import PhaseCurves, interpolate_exact, propagate_exact, sigma_of_x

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


@dataclass(frozen=True, eq=False)
class StanceProbe:
    """The probe curves of one stance foot (apex velocities :data:`PROBE_VELOCITIES`), from the
    foot back to ``x_back`` and forward to ``x_ahead`` [m]: what :func:`apex_w_through` needs
    for every state between, whatever its velocity."""

    path: ComPath
    foot: np.ndarray
    back: PhaseCurves | None      # foot -> x_back (2 rows), None when x_back is the foot
    ahead: PhaseCurves | None     # foot -> x_ahead

    @classmethod
    def build_all(cls, path: ComPath, feet, x_back, x_ahead) -> list["StanceProbe"]:
        """The probes of every foot of ``feet`` (n, 2), back to ``x_back`` and forward to
        ``x_ahead`` (n,) [m]: all their curves in one propagation."""
        feet = np.atleast_2d(np.asarray(feet, float))
        v = np.asarray(PROBE_VELOCITIES, float)
        n, k = len(feet), len(v)
        ends = np.stack([np.asarray(x_back, float), np.asarray(x_ahead, float)], axis=1)
        rows = np.repeat(np.arange(n), 2 * k)             # foot i: (back, v...), (ahead, v...)
        to = np.repeat(ends.reshape(-1), k)
        curves = propagate_exact(path, feet[rows], np.tile(v, 2 * n), to, nodes=PROBE_NODES,
                                 subdivide=PROBE_SUBDIVIDE)
        side = lambda i, j: None if abs(ends[i, j] - feet[i, 0]) <= AT_APEX else \
            curves.take(slice((2 * i + j) * k, (2 * i + j + 1) * k))
        return [cls(path, feet[i], side(i, 0), side(i, 1)) for i in range(n)]

    def _side(self, x: float):
        """(curves, node count up to and including the panel holding x), or None when x lies
        outside the probe curves or they are not valid up to it."""
        curves = self.back if x < self.foot[0] else self.ahead
        if curves is None:
            return None
        sig = curves.sigma
        lo, hi = min(sig[0, 0], sig[0, -1]), max(sig[0, 0], sig[0, -1])
        s = float(sigma_of_x(self.path, x))
        if not lo <= s <= hi:
            return None
        P, n = curves.panel_shape
        panels = sig[0].reshape(P, n)
        inside = (np.minimum(panels[:, 0], panels[:, -1]) <= s) & \
            (s <= np.maximum(panels[:, 0], panels[:, -1]))
        upto = (int(np.argmax(inside)) + 1) * n
        if not (curves.valid[:, :upto].all() and np.isfinite(curves.w[:, :upto]).all()):
            return None
        return curves, upto, s

    def w_at(self, x: float, v=PROBE_VELOCITIES) -> np.ndarray | None:
        """w [m^2/s^2] at ``x`` of the foot's curves with apex velocities ``v`` (closed form
        from the two probe curves), or None where the probe cannot tell (propagate then); also
        None for a curve whose w is not positive at every probe node up to x's panel."""
        found = self._side(x)
        if found is None:
            return None
        curves, upto, s = found
        wa, wb = interpolate_exact(curves, curves.w, np.full(2, s))
        a, b = PROBE_VELOCITIES
        v2 = np.asarray(v, float) ** 2
        phi = (curves.w[1, :upto] - curves.w[0, :upto]) / (b * b - a * a)
        psi = curves.w[0, :upto] - a * a * phi
        if not (v2[:, None] * phi + psi > 0).all():
            return None
        at_phi, at_psi = (wb - wa) / (b * b - a * a), wa - a * a * (wb - wa) / (b * b - a * a)
        return v2 * at_phi + at_psi


def apex_w_through(path: ComPath, foot, x: float, xd: float,
                   probe: StanceProbe | None = None) -> float:
    """The apex ``w = v_apex^2`` [m^2/s^2] over ``foot`` of the phase curve through the CoM
    state (``x`` [m], ``xd`` [m/s]) on ``path``; NaN when the foot's curves fail between the
    foot and ``x`` (the contact is singular there: the path's tangent passes below the foot).

    The result may be <= 0: then no curve with a forward apex passes through the state.
    """
    foot = np.asarray(foot, float)
    if abs(x - foot[0]) <= AT_APEX:
        return float(xd * xd)
    a, b = PROBE_VELOCITIES
    found = None if probe is None else probe.w_at(x)
    wa, wb = _w_at(path, foot, [a, b], x) if found is None else found
    if not (np.isfinite(wa) and np.isfinite(wb)) or wb <= wa:
        return math.nan
    # w(x) = w_apex Phi + Psi: Phi = (wb - wa) / (b^2 - a^2), Psi = wa - a^2 Phi
    return float(a * a + (xd * xd - wa) * (b * b - a * a) / (wb - wa))


def apex_velocity_through(path: ComPath, foot, x: float, xd: float, *, stance: int = 0,
                          probe: StanceProbe | None = None) -> float:
    """The apex velocity [m/s] over ``foot`` (foothold index ``stance``, for messages) of the
    phase curve through (``x``, ``xd``); ``probe``: the foot's :class:`StanceProbe`, when
    kept.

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
    w = apex_w_through(path, foot, x, xd, probe)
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
    if x < foot[0] and (probe is None or probe.w_at(x, [v]) is None) \
            and not np.isfinite(_w_at(path, foot, [v], x)[0]):
        raise InfeasibleError(f"cannot recover: {where} stalls before the apex of the stance "
                              "foot: no foothold carries it to the next apex", step=1)
    return v


def velocity_schedule_step(v: float, target: float, max_change: float | None) -> float:
    """The next apex velocity [m/s] from ``v`` towards ``target``, changed by at most
    ``max_change`` [m/s] (None: no bound, the target at once)."""
    if max_change is None:
        return float(target)
    return float(v + min(max(target - v, -max_change), max_change))
