"""The double support of a few steps by Newton's method with a fresh Jacobian at every
iterate, the residual and both differences in one propagation (docs/replanning.md).

:func:`~planner.phase.double_support.solve_double_support` takes the Jacobian by differences
once every :data:`~planner.phase.double_support.REFRESH` iterations (in a propagation of its
own) and Broyden's update between: about six propagations of the double-support curve per
step from the instant switch. A propagation of a few rows costs about what one row costs (its
numpy calls, not its nodes, take the time), so evaluating each iterate together with its two
differences (three rows per step) gives Newton's quadratic convergence at one propagation per
iterate: four or five per step. The same conditions, tolerances, bounds and step halving; the
root agrees with the Broyden solver's to the tolerances (not bit for bit).
"""

from __future__ import annotations

import numpy as np

from ..geometry.path import ComPath
from .curves import PhaseCurves, nan_to_num
from . import double_support
from .double_support import (DONE, DS_NODES, FD_STEP, MAX_HALVINGS, MAX_NEWTON, T_TOL, W_TOL,
                             DoubleSupportSolution, finished, newton_move, starting_support,
                             support_residuals)
from .spectral import interpolate, panel


class Interpolant:
    """:func:`~planner.phase.curves.interpolate_exact` of fixed node values of a batch of
    exact curves, at σ given again and again (a Newton iteration): each panel's σ bounds are
    found once. The same numbers as ``interpolate_exact(curves.take(rows), values[rows],
    sigma)``."""

    def __init__(self, curves: PhaseCurves, values: np.ndarray):
        P, n = curves.panel_shape
        B = values.shape[0]
        sig = curves.sigma.reshape(B, P, n)
        self.start, end = sig[:, :, 0], sig[:, :, -1]
        self.width = end - self.start
        self.lo, self.hi = np.minimum(self.start, end), np.maximum(self.start, end)
        self.nonempty = self.hi > self.lo
        self.values = values.reshape(B, P, n)
        self.panels, self.pan = P, panel(n)

    def __call__(self, rows: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        """The interpolant of rows ``rows`` (indices into the batch) at σ (len(rows),)."""
        if self.panels == 1:     # one panel: it is the first holding σ, or the first of none
            j = np.zeros(len(rows), int)
        else:
            inside = ((sigma[:, None] >= self.lo[rows] - 1e-14)
                      & (sigma[:, None] <= self.hi[rows] + 1e-14) & self.nonempty[rows])
            j = np.argmax(inside, axis=1)
        width = self.width[rows, j]
        tloc = np.minimum(np.maximum(                                   # np.clip to [-1, 1]
            2.0 * (sigma - self.start[rows, j]) / np.where(width != 0, width, 1.0) - 1.0,
            -1.0), 1.0)
        return interpolate(self.values[rows, j], tloc, self.pan)


def halvings(ra, rb, da, db, lo, hi, width) -> np.ndarray:
    """The scale ``2^-k`` (k <= :data:`MAX_HALVINGS`) of each row's Newton step ``(da, db)``
    from ``(ra, rb)`` that keeps ``ra + s da >= lo``, ``rb + s db <= hi`` and the double
    support wider than 0.02 ``width``: the fewest halvings, from the bounds' closed form
    (each is linear in the scale), up to rounding at a bound (the caller checks)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        s_max = np.where(da < 0, (ra - lo) / -da, np.inf)
        s_max = np.minimum(s_max, np.where(db > 0, (hi - rb) / db, np.inf))
        s_max = np.minimum(s_max, np.where(da > db, 0.98 * width / (da - db), np.inf))
        k = np.where(s_max < 1.0, np.ceil(-np.log2(np.maximum(s_max, 2.0 ** -MAX_HALVINGS))),
                     0.0)
    return np.ldexp(1.0, -np.minimum(k, MAX_HALVINGS).astype(int))


def solve_double_support_fused(path: ComPath, back_curves: PhaseCurves,
                               front_curves: PhaseCurves, sig_tp, xd_tp, duration: float,
                               profile: str = "smoothstep", nodes: int = DS_NODES,
                               guess=None) -> DoubleSupportSolution:
    """:func:`~planner.phase.double_support.solve_double_support` (the same arguments and
    result) by Newton's method with the Jacobian by differences at every iterate, taken in the
    iterate's own propagation (module docstring)."""
    back, front = back_curves.foot, front_curves.foot
    B = len(back)
    sig_b, sig_f = back_curves.sigma[:, 0], front_curves.sigma[:, -1]
    at_back = Interpolant(back_curves, nan_to_num(back_curves.w))
    at_front = Interpolant(front_curves, nan_to_num(front_curves.w))
    lo_bound, hi_bound = sig_b, sig_f
    a, b = starting_support(path, sig_tp, xd_tp, duration, lo_bound, hi_bound, guess)

    def residual(rows, a, b):
        ds = double_support.propagate_double(path, back[rows], front[rows], at_back(rows, a),
                                             a, b, profile, nodes, lean=True)
        return support_residuals(ds, at_front(rows, b), duration)

    active = np.arange(B)
    solved = []        # (rows, r1, r2, curves) of the rows done, as evaluated at their (a, b)
    stuck = np.zeros(B, int)
    for _it in range(MAX_NEWTON):
        if not active.size:
            break
        n = len(active)
        ra, rb = a[active], b[active]
        lo, hi = lo_bound[active], hi_bound[active]
        # the iterate and its differences towards the inside of the curves, in one batch
        h = FD_STEP * np.maximum(rb - ra, 1e-6)
        hb = np.where(rb + h > hi, -h, h)
        r1all, r2all, ds = residual(np.concatenate([active, active, active]),
                                    np.concatenate([ra, ra + h, ra]),
                                    np.concatenate([rb, rb, rb + hb]))
        r1, r2 = r1all[:n], r2all[:n]
        done = (np.abs(r1) <= W_TOL * DONE) & (np.abs(r2) <= T_TOL * DONE) & (rb > ra)
        if done.any():     # (a, b) stay: the final evaluation is this one, kept
            solved.append((active[done], r1[done], r2[done], ds.take(np.flatnonzero(done))))
        keep = ~done
        if not keep.any():
            active = active[keep]
            break
        active, ra, rb, r1, r2, lo, hi, h, hb = (v[keep] for v in (active, ra, rb, r1, r2, lo,
                                                                    hi, h, hb))
        r1a, r2a = r1all[n:2 * n][keep], r2all[n:2 * n][keep]
        r1b, r2b = r1all[2 * n:][keep], r2all[2 * n:][keep]
        jacobian = ((r1a - r1) / h, (r1b - r1) / hb, (r2a - r2) / h, (r2b - r2) / hb)
        # the halvings each row needs from the bounds' closed form, then checked
        active = newton_move(a, b, stuck, active, ra, rb, jacobian, r1, r2, lo, hi, halvings)
    return finished(solved, residual, a, b, lo_bound, hi_bound)
